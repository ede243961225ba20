id: nearaccident/CrossTraffic-v0
description: >-
  H-ReIL's Cross Traffic: a building hides the crossing road; with probability 0.5 a car
  that never yields comes from behind it.
config:
  ego_start_distance: 55.0
  ego_start_speed: 10.0
  ado_approach: west
  ado_behaviours: {run: 0.5, absent: 0.5}
  ado_speed_range: [8.0, 12.0]
  ado_arrival_speed: 18.0
  ado_arrival_offset_s: [-0.6, 0.4]
  # The building fills the corner between the ego's approach (x = 2, driving north) and
  # the ado's (y = 2, driving east): 8 m to the side of the ego's lane centre and 14 m
  # before the ado's, so from the ego's lane the crossing road shows only within ~14 m
  # of it (the farther the ado, the later).
  occluders:
    - [[-6.0, 16.0], [-6.0, 110.0], [-110.0, 110.0], [-110.0, 16.0]]
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even, 7.82 s in
  # `python -m nearaccident.family.choose_lambda --episodes 300` (run seed 99), rounded. See docs/nearaccident-family.md.
  collision_cost_s: 8.0
