id: nearaccident/UnprotectedTurn-v0
description: >-
  H-ReIL's Unprotected Turn: the ego turns left across the oncoming through lane; a truck
  waiting to turn left the other way, pulled forward out of its left-turn pocket beside the
  centreline, hides that lane, and with probability 0.7 an oncoming car comes straight through.
config:
  ego_turn: left
  ego_start_distance: 45.0
  ego_start_speed: 10.0
  # the urban speed limit, 50 km/h: on the approach the ego passes the truck slowly enough
  # for a car it cannot see yet to reach it (docs/nearaccident-family.md, "what the truck hides")
  ego_speed_range: [0.0, 14.0]
  # the modes wait nosed up to the oncoming lane: only from there does the view open past the truck
  ego_stop_buffer: 0.25
  success_distance: 10.0
  ado_approach: north
  # the oncoming approach has a left-turn pocket beside the centreline (where the truck came from)
  # and its through lane, which the car drives, one lane width further out (x = -6 m)
  ado_turn_pocket: true
  ado_behaviours: {run: 0.7, absent: 0.3}
  ado_speed_range: [12.0, 16.0]
  ado_arrival_speed: 14.0
  # the car reaches the conflict point 0.1-0.7 s after an ego accelerating to 14 m/s would: it is behind
  # the truck while that ego could still stop
  ado_arrival_offset_s: [0.1, 0.7]
  # no car here yields; aggressive believes a visible car that could still stop at its line braking at
  # <= 1.2 x this (3.6 m/s^2) will, so it reacts to a car it sees in time: it is the truck that fools it
  ado_yield_decel: 3.0
  occluders:
    # the truck, 2.5 m x 10 m, facing the ego, its left side 0.1 m from the centreline (x = 0), front 4 m
    # north of the intersection centre (its stop line is at y = -11 m); 2.3 m clear of the ego's route
    - [[-2.6, -14.0], [-0.1, -14.0], [-0.1, -4.0], [-2.6, -4.0]]
  noise_position_m: 0.3
  noise_speed_mps: 0.3
  # lambda [s], fixed once before any learned agent: the timid/aggressive break-even
  # (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid) of a pilot run of
  # the two modes alone, rounded: `python -m nearaccident.family.choose_lambda --episodes 500 --env
  # nearaccident/UnprotectedTurn-v0` (run seed 99) gave 11.82 s (re-fixed when the pocket and the
  # truck's position were introduced; no learned agent existed for this scenario). See
  # docs/nearaccident-family.md.
  collision_cost_s: 12.0
