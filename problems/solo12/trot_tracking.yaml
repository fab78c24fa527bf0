# Solo12 trotting as the paper's code set it up (`createProblemStateTracking`,
# research note §2.4): a whole-body state-tracking problem (weight 1e5) around
# a reference from the kino-dynamic planner, on the original trot's contact
# schedule (300 knots of 10 ms, diagonal pairs, FR+HL first), with friction
# cones (2e-3) and control regularisation (1e-3), Baumgarte gains [0, 50],
# and no swing-foot or CoM cost. The reference is planned from
# ../plans/solo12_trot.yaml when the problem is built (0.3 s); a
# reference.json written by `crocus plan` can be given instead.
# Contact points: the feet (`*_FOOT` frames, the centres of the foot
# spheres). The original named the `*_ANKLE` frames, which in this URDF (and
# in robot_properties_solo's) are the same points: the fixed ankle joints'
# frames; its 1.5 cm "ankle offset" shifted the reference instead (see the
# book's planning chapter). `FL_ANKLE` … here give the same problem.
name: solo12-trot-tracking
description: Solo12 trot tracking a kino-dynamic reference (the paper's Table I setting, 300 knots)

robot:
  urdf: ../robots/solo12.urdf
  srdf: ../robots/solo12.srdf
  base: free_flyer
x0: {trajectory: ../plans/solo12_trot.yaml}
dt: 0.01

contact: {type: point, force_frame: local_world_aligned, gains: [0, 50]}

costs:
  stateTrack:
    residual: state
    reference: {trajectory: ../plans/solo12_trot.yaml}
    weight: 1.0e5
    activation:
      weighted_quad:       # the original's squared weights: 0.1 on positions, 1e-3 on velocities
        base_position: 0.1
        base_orientation: 0.1
        joints: 0.1
        base_linear_velocity: 1.0e-3
        base_angular_velocity: 1.0e-3
        joint_velocities: 1.0e-3
  frictionCone: {residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 2.0e-3}
  ctrlReg: {residual: control, weight: 1.0e-3}

templates:
  support:
    contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]
    costs: [stateTrack, frictionCone, ctrlReg]

# The contact schedule of the same reference: a phase per run of knots with
# the same feet down (the swings of ../plans/solo12_trot.yaml: [26,50)
# [61,85) [96,120) [131,155) [166,190) [201,224) [235,259), FR+HL first);
# the lifted feet are `swing` frames without a swing cost (the studies place
# their blocks where they land).
phases:
  - name: trot
    schedule: {trajectory: ../plans/solo12_trot.yaml}
    costs: [stateTrack, frictionCone, ctrlReg]
terminal: {use: support, costs: [stateTrack]}

solver: {kind: fddp, max_iter: 200, init: quasi_static}
