Option Explicit

' Animation of the mass-spring system.
'
' This is the macro of the paper's "Animation" command button
' (CommandButton1_Click), written as a public macro so that the
' "Animation" button on the sheet {ms} can call it.
'
' The solution u(t), v(t) is already computed in {ms}!{tuv}
' (t, u, v). The macro copies it, one line (row) at a time, into the
' columns that the charts draw. DoEvents lets Excel redraw the charts
' at every line, so the curves grow as the time goes on.
'
' Note: in this workbook {time_cell} (the current time) and the animation columns
' hold formulas. Like the macro in the paper, this macro overwrites them
' with values. Moving any scroll bar runs ResetAnimation (below), which
' puts the formulas back.

Public Sub Animate()
    Dim Line As Long            ' the line (row) being copied
    Dim Spring As Worksheet     ' sheet 1: time history of the motion
    Dim State As Worksheet      ' sheet 2: the state curve (u, v)

    Set Spring = Worksheets("{ms}")
    Set State = Worksheets("{ts}")

    Spring.Range("{anim_u}").ClearContents  ' delete all cells from {anim_u_first} to {anim_u_last}
    Spring.Range("{anim_state}").ClearContents  ' delete all cells from {anim_state_first} to {anim_state_last}
    State.Range("{anim_xyz}").ClearContents   ' delete all cells from {anim_xyz_first} to {anim_xyz_last} in sheet 2
    Spring.Cells({flag_row}, {flag_col}).Value = 1            ' {flag_cell} = 1: the animation flag (the paper's "Hide")

    For Line = {first_row} To {last_row}
        DoEvents                            ' let Excel redraw the charts
        ' put in {time_cell} the value of time that is in {t}
        Spring.Cells({time_row}, {time_col}).Value = Spring.Cells(Line, {t_col}).Value
        ' put in {anim_u}, one by one, the displacements of {u}
        Spring.Cells(Line, {anim_u_col}).Value = Spring.Cells(Line, {u_col}).Value
        ' put in {anim_state_u} the displacements of {u}
        Spring.Cells(Line, {anim_state_u_col}).Value = Spring.Cells(Line, {u_col}).Value
        ' put in {anim_state_v} the velocities of {v}
        Spring.Cells(Line, {anim_state_v_col}).Value = Spring.Cells(Line, {v_col}).Value
        ' sheet 2: copy {xyz_cols} (t, u, v) into {anim_xyz_cols}, the columns of the state curve
        State.Cells(Line, {anim_x_col}).Value = State.Cells(Line, {x_col}).Value
        State.Cells(Line, {anim_y_col}).Value = State.Cells(Line, {y_col}).Value
        State.Cells(Line, {anim_z_col}).Value = State.Cells(Line, {z_col}).Value
    Next Line
End Sub

' Put back the formulas that Animate replaced with values, so that the
' scroll bars drive the curves and the spring again. With its formula
' back, the flag {flag_cell} is 0 at the last time: the curves are blue, static.
' Every scroll bar of the workbook runs this macro when it is moved.
' (The formulas below are the workbook's own, filled in by xlbuild. Each
' goes into the first row, then FillDown copies it down, shifting its row
' references as Excel's fill handle does.)

Public Sub ResetAnimation()
    Dim Spring As Worksheet
    Dim State As Worksheet

    Set Spring = Worksheets("{ms}")
    Set State = Worksheets("{ts}")
    If Spring.Range("{flag_cell}").HasFormula Then Exit Sub  ' nothing to put back

    Spring.Range("{time_cell}").Formula = "{formula_time}"
    Spring.Range("{flag_cell}").Formula = "{formula_flag}"
    Spring.Range("{anim_u_first}").Formula = "{formula_anim_u}"
    Spring.Range("{anim_u}").FillDown
    Spring.Range("{anim_state_u_first}").Formula = "{formula_anim_state_u}"
    Spring.Range("{anim_state_u}").FillDown
    Spring.Range("{anim_state_v_first}").Formula = "{formula_anim_state_v}"
    Spring.Range("{anim_state_v}").FillDown
    State.Range("{anim_x_first}").Formula = "{formula_anim_x}"
    State.Range("{anim_x}").FillDown
    State.Range("{anim_y_first}").Formula = "{formula_anim_y}"
    State.Range("{anim_y}").FillDown
    State.Range("{anim_z_first}").Formula = "{formula_anim_z}"
    State.Range("{anim_z}").FillDown
End Sub
