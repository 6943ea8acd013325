Option Explicit

' Animation of the exercise workbook.
'
' The paper's Animate copies the solution, row by row, into the columns
' the charts draw. In the exercise those columns are the students' own
' formulas, so this macro copies nothing: it moves the t scroll bar, one
' row at a time, from the first row to the last, and the students'
' formulas (the animated columns, the spring) follow the current time.
' DoEvents lets Excel redraw the charts at every row.

Public Sub Animate()
    Dim Line As Long            ' the row (the t scroll bar's position)
    Dim Spring As Worksheet

    Set Spring = Worksheets("{ms}")
    For Line = 0 To {last}
        Spring.Range("{helper}").Value = Line   ' the t bar's cell: the time is row Line's
        DoEvents                                ' let Excel redraw the charts
    Next Line
End Sub
