# A flag choreography on an ABB IRB 120, timed to a beat grid (§7.3.4 of the seed: a robot
# waves a flag to music from a small library of movements, Fig. 7.7, and the time scaling
# of §4.5 sets each movement's duration in beats). Every primitive lasts a whole number of
# beats and every transition one beat, so each movement starts on a beat.
#   planner build examples/flag.yaml --out build/flag
robot: abb_irb120
libraries:
  flag: libraries/flag                # made by tools/make_flag_library.py
workspace:
  # W: the flag's home position, in front of the robot and above its base; axes as the
  # base's (x toward the audience, y to the robot's left, z up).
  translation: [0.40, 0.0, 0.45]      # m, in the base frame
tool:
  xyz: [0, 0, 0.10]                   # m: the TCP is the top of a 10 cm stick
  mass: 0.2                           # kg, stick and flag
orientation:
  rpy: [0, 60, 0]                     # degrees, T in W: the stick leans 60° toward the audience
ik: {mode: analytic, branch: offline}
tempo: 120                            # bpm: a beat is 60/120 = 0.5 s
sequence:
  # time_scale = beats × 0.5 s / the primitive's own duration (library README).
  # Each item starts away from where the previous one ended (translations in m, in W):
  # where an exit meets the next entry the composer joins them with no transition.
  - primitive: flag/raise             # 0.8 s → 2 beats: up to home
    place: {time_scale: 1.25}
  - primitive: flag/wave              # 1.6 s → 4 beats, 4 cm above home
    transition: {beats: 1}
    place: {translation: [0, 0, 0.04], time_scale: 1.25}
  - primitive: flag/circle            # 2.5 s → 4 beats, on the robot's left
    transition: {beats: 1}
    place: {translation: [0, 0.06, -0.02], time_scale: 0.8}
  - primitive: flag/figure_eight      # 3.2 s → 4 beats, turned 20° toward the right
    transition: {beats: 1}
    place: {translation: [0, -0.03, 0.03], rotation: [0, 0, -20], time_scale: 0.625}
  - primitive: flag/lower             # 0.8 s → 2 beats: from home down
    transition: {beats: 1}
    place: {time_scale: 1.25}
method: optimized
outputs:
  step: 0.01                          # s
  program: FLAG                       # RAPID module FLAG.mod
  formats: [rapid, xml, joints]
  min_step: 0.01                      # s, the IRC5's shortest move (§7.3.3)
  zone: 1                             # mm
