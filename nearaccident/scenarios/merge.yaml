id: nearaccident/Merge-v0
description: >-
  H-ReIL's Merge: the ego turns right into the perpendicular road, where a car approaches
  from behind the merge point; it yields (brakes late to stop before the merge, p = 0.5)
  or ignores the ego.
config:
  ego_turn: right
  ego_start_distance: 50.0
  ego_start_speed: 10.0
  success_distance: 10.0
  ado_approach: west
  ado_behaviours: {run: 0.5, yield: 0.5}
  ado_speed_range: [8.0, 12.0]
  ado_arrival_speed: 18.0
  ado_arrival_offset_s: [-0.2, 0.8]
  ado_stop_distance: 12.0
  ado_yield_decel: 5.0
  occluders: []
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run of
  # the two modes alone, rounded: `python -m nearaccident.family.choose_lambda --episodes 500` (run seed 99) gave
  # 23.11 s. See docs/nearaccident-family.md.
  collision_cost_s: 23.0
