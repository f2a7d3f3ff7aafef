MODULE SPLIT_1
  ! planner: 5 moves over 0.040 s for abb_irb120 (IRC5), joints in degrees; 2023-11-14T22:13:20Z (part 1/3)
  CONST jointtarget jt1 := [[11.4592,-5.7296,17.1887,0.0000,-40.1070,57.2958],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt2 := [[11.7456,-5.7181,16.9596,1.7186,-39.9925,57.2786],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  PROC SPLIT_run1()
    MoveAbsJ jt1, v100, fine, tool0;
    MoveAbsJ jt2, v1000\T:=0.010, z7, tool0;
  ENDPROC
ENDMODULE
