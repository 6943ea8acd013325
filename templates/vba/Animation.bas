Option Explicit

' Animation of the mass-spring system.
'
' This is the macro of the paper's "Animation" command button
' (CommandButton1_Click), written as a public macro so that the
' "Animation" button on the sheet MassSpring can call it.
'
' The solution u(t), v(t) is already computed in MassSpring!B13:D513
' (t, u, v). The macro copies it, one line (row) at a time, into the
' columns that the charts draw. DoEvents lets Excel redraw the charts
' at every line, so the curves grow as the time goes on.
'
' Note: in this workbook C9 (the current time) and the animation columns
' hold formulas. Like the macro in the paper, this macro overwrites them
' with values. Moving any scroll bar runs ResetAnimation (below), which
' puts the formulas back.

Public Sub Animate()
    Dim Line As Long            ' the line (row) being copied
    Dim Spring As Worksheet     ' sheet 1: time history of the motion
    Dim State As Worksheet      ' sheet 2: the state curve (u, v)

    Set Spring = Worksheets("MassSpring")
    Set State = Worksheets("TimeState")

    Spring.Range("F13:F513").ClearContents  ' delete all cells from F13 to F513
    Spring.Range("H13:I513").ClearContents  ' delete all cells from H13 to I513
    State.Range("E13:G513").ClearContents   ' delete all cells from E13 to G513 in sheet 2
    Spring.Cells(9, 6).Value = 1            ' F9 = 1: the animation flag (the paper's "Hide")

    For Line = 13 To 513
        DoEvents                            ' let Excel redraw the charts
        ' put in C9 the value of time that is in B13:B513
        Spring.Cells(9, 3).Value = Spring.Cells(Line, 2).Value
        ' put in F13:F513, one by one, the displacements of C13:C513
        Spring.Cells(Line, 6).Value = Spring.Cells(Line, 3).Value
        ' put in H13:H513 the displacements of C13:C513
        Spring.Cells(Line, 8).Value = Spring.Cells(Line, 3).Value
        ' put in I13:I513 the velocities of D13:D513
        Spring.Cells(Line, 9).Value = Spring.Cells(Line, 4).Value
        ' sheet 2: copy A:C (t, u, v) into E:G, the columns of the state curve
        State.Cells(Line, 5).Value = State.Cells(Line, 1).Value
        State.Cells(Line, 6).Value = State.Cells(Line, 2).Value
        State.Cells(Line, 7).Value = State.Cells(Line, 3).Value
    Next Line
End Sub

' Put back the formulas that Animate replaced with values, so that the
' scroll bars drive the curves and the spring again. With its formula
' back, the flag F9 is 0 at the last time: the curves are blue, static.
' Every scroll bar of the workbook runs this macro when it is moved.
' (The formulas below are the workbook's own, filled in by xlbuild. Each
' goes into the first row, then FillDown copies it down, shifting its row
' references as Excel's fill handle does.)

Public Sub ResetAnimation()
    Dim Spring As Worksheet
    Dim State As Worksheet

    Set Spring = Worksheets("MassSpring")
    Set State = Worksheets("TimeState")
    If Spring.Range("F9").HasFormula Then Exit Sub  ' nothing to put back

    Spring.Range("C9").Formula = "{time}"
    Spring.Range("F9").Formula = "{flag}"
    Spring.Range("F13").Formula = "{anim_u}"
    Spring.Range("F13:F513").FillDown
    Spring.Range("H13").Formula = "{anim_state_u}"
    Spring.Range("H13:H513").FillDown
    Spring.Range("I13").Formula = "{anim_state_v}"
    Spring.Range("I13:I513").FillDown
    State.Range("E13").Formula = "{state_x}"
    State.Range("E13:E513").FillDown
    State.Range("F13").Formula = "{state_y}"
    State.Range("F13:F513").FillDown
    State.Range("G13").Formula = "{state_z}"
    State.Range("G13:G513").FillDown
End Sub
