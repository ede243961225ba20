id: nearaccident/HaltingCar-v0
description: >-
  H-ReIL's Halting Car: a lead car ahead of the ego on its lane; with probability 0.5 it
  brakes hard (8 m/s², harder than the ego's 5) to a stop before or inside the crossing,
  waits, then drives on.
config:
  ego_start_distance: 100.0
  ego_start_speed: 10.0
  success_distance: 10.0
  ado_approach: south            # the ego's own approach: the ado is a lead car
  ado_behaviours: {run: 0.5, halt: 0.5}
  ado_speed_range: [14.0, 17.0]
  ado_start_gap: [15.0, 25.0]
  ado_halt_at: [-10.0, 2.0]
  ado_halt_decel: 8.0
  ado_halt_wait_s: [1.0, 3.0]
  ado_resume_accel: 3.0
  occluders: []
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run of
  # the two modes alone, rounded: `python -m nearaccident.family.choose_lambda --episodes 500` (run seed 99) gave
  # 11.14 s. See docs/nearaccident-family.md.
  collision_cost_s: 11.0
