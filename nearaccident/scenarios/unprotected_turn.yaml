id: nearaccident/UnprotectedTurn-v0
description: >-
  H-ReIL's Unprotected Turn: the ego turns left; a truck waiting in the crossing to turn
  left the other way hides the oncoming lane, and with probability 0.5 an oncoming car
  comes straight through.
config:
  ego_turn: left
  ego_start_distance: 45.0
  ego_start_speed: 10.0
  success_distance: 10.0
  ado_approach: north
  ado_behaviours: {run: 0.5, absent: 0.5}
  ado_speed_range: [8.0, 12.0]
  ado_arrival_speed: 18.0
  ado_arrival_offset_s: [-0.6, 0.4]
  occluders:
    - [[0.0, -20.0], [2.5, -20.0], [2.5, -10.0], [0.0, -10.0]]
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run of
  # the two modes alone, rounded: `scripts/family_lambda.py --episodes 500` (run seed 99) gave
  # 10.86 s. See docs/nearaccident-family.md.
  collision_cost_s: 11.0
