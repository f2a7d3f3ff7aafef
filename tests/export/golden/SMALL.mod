MODULE SMALL
  ! planner: 5 moves over 0.040 s for abb_irb120 (IRC5), joints in degrees; 2023-11-14T22:13:20Z
  CONST zonedata z7 := [FALSE,7.0000,10.5000,10.5000,1.0500,10.5000,1.0500];
  CONST jointtarget jt1 := [[11.4592,-5.7296,17.1887,0.0000,-40.1070,57.2958],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt2 := [[11.7456,-5.7181,16.9596,1.7186,-39.9925,57.2786],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt3 := [[12.0321,-5.6837,16.7304,3.4357,-39.8779,57.2270],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt4 := [[12.3186,-5.6264,16.5012,5.1497,-39.7633,57.1411],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt5 := [[12.6051,-5.5462,16.2720,6.8590,-39.6487,57.0208],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  PROC main()
    TPWrite "SMALL: 5 moves, 0.040 s";
    MoveAbsJ jt1, v100, fine, tool0;
    SoftAct 1, 20;
    SoftAct 2, 20;
    SoftAct 3, 20;
    SoftAct 4, 20;
    SoftAct 5, 20;
    SoftAct 6, 20;
    MoveAbsJ jt2, v1000\T:=0.010, z7, tool0;
    MoveAbsJ jt3, v1000\T:=0.010, z7, tool0;
    MoveAbsJ jt4, v1000\T:=0.010, z7, tool0;
    MoveAbsJ jt5, v1000\T:=0.010, fine, tool0;
    SoftDeact;
  ENDPROC
ENDMODULE
