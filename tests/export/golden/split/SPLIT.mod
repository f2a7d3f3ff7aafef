MODULE SPLIT
  ! planner: 5 moves over 0.040 s for abb_irb120 (IRC5), joints in degrees; 2023-11-14T22:13:20Z
  CONST zonedata z7 := [FALSE,7.0000,10.5000,10.5000,1.0500,10.5000,1.0500];
  PROC main()
    TPWrite "SPLIT: 5 moves in 3 parts, 0.040 s";
    SPLIT_run1;
    SPLIT_run2;
    SPLIT_run3;
  ENDPROC
ENDMODULE
