id: nearaccident/HiddenIntent-v0
description: >-
  A crossing car that may run its stop line or brake late to stop at it; its type shows
  only when it starts braking, inside a fast ego's stopping distance.
config:
  ego_start_distance: 55.0
  ego_start_speed: 10.0
  ado_approach: west
  ado_behaviours: {run: 0.5, yield: 0.5}
  ado_speed_range: [8.0, 12.0]
  ado_arrival_speed: 18.0
  ado_arrival_offset_s: [-0.6, 0.4]
  ado_stop_distance: 9.0
  ado_yield_decel: 5.0
  occluders: []
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run
  # of the two modes alone, rounded: `python -m nearaccident.family.choose_lambda --episodes 1000` (run seed 99)
  # gave 12.51 s (the first 300-episode pilot gave 12.29 s). See docs/nearaccident-family.md.
  collision_cost_s: 13.0
