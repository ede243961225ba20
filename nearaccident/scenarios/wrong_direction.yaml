id: nearaccident/WrongDirection-v0
description: >-
  H-ReIL's Wrong Direction: an oncoming car comes down the ego's lane on the far side of
  the crossing and swerves back into its own lane, early (p = 0.6) or very late (p = 0.4).
config:
  ego_start_distance: 80.0
  ego_start_speed: 10.0
  success_distance: 40.0
  ado_approach: north
  ado_lane_offset: 4.0           # one lane width: in the ego's lane
  ado_behaviours: {swerve_early: 0.6, swerve_late: 0.4}
  ado_speed_range: [9.0, 11.0]
  ado_arrival_speed: 18.0
  ado_arrival_offset_s: [0.0, 0.6]
  ado_swerve_early_at: [40.0, 50.0]
  ado_swerve_late_at: [3.0, 9.0]
  ado_swerve_length: 12.0
  occluders: []
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run of
  # the two modes alone, rounded: `python -m nearaccident.family.choose_lambda --episodes 500` (run seed 99) gave
  # 17.96 s. See docs/nearaccident-family.md.
  collision_cost_s: 18.0
