# The trot of the paper's Table I (Hammoud, Khadiv, Righetti, RA-L 2021), as
# its code's planner ran it: 300 knots of 10 ms, diagonal pairs swinging
# over the original's contact schedule (`quadruped_contact_activation.dat`:
# FR+HL first, 7 swing phases), the base moving +0.605 m in x.
#
# The original's footholds came from its planner configuration, which is not
# available; here every foot ends 0.605 m ahead: FR and HL (4 swings) take a
# half step, two full steps and a half step, FL and HR (3 swings) three
# full steps (0.2017 m).
#
#   crocus plan problems/plans/solo12_trot.yaml --out out/plans/solo12_trot
name: solo12-trot
robot:
  urdf: ../robots/solo12.urdf
  srdf: ../robots/solo12.srdf
  posture: standing
plan:
  dt: 0.01
  knots: 300
  feet: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
  step: [0.20167, 0.0, 0.0]
  com_shift: [0.605, 0.0, 0.0]
  friction: 0.7
  reach: 0.45
  swing_height: 0.05
  swings:
    - {feet: [FR_FOOT, HL_FOOT], knots: [26, 50], step: [0.10083, 0.0, 0.0]}
    - {feet: [FL_FOOT, HR_FOOT], knots: [61, 85]}
    - {feet: [FR_FOOT, HL_FOOT], knots: [96, 120]}
    - {feet: [FL_FOOT, HR_FOOT], knots: [131, 155]}
    - {feet: [FR_FOOT, HL_FOOT], knots: [166, 190]}
    - {feet: [FL_FOOT, HR_FOOT], knots: [201, 224]}
    - {feet: [FR_FOOT, HL_FOOT], knots: [235, 259], step: [0.10083, 0.0, 0.0]}
