"""Where do a model's border contacts happen? ``python where.py MODEL_DIR AGENT``.

One 2-lap race of 5 cars driven by the model (oval, reset seed 7, 0.5 m start jitter);
prints every border contact begin as (step, car, outer, inner, arc length [m],
lateral offset [m], speed [m/s]).
"""

import sys

import numpy as np

import racing
from benchmarks import agents

model, name = sys.argv[1], sys.argv[2]
agent = agents.make(name, "racing/Oval-v0", model_dir=model, seed=0)
env = racing.parallel_env(track="oval", laps=2, max_steps=1500, start_jitter=0.5)
obs, _ = env.reset(seed=7)
prev = np.zeros((5, 4), dtype=int)
events = []
while env.agents:
    live = list(env.agents)
    actions, _ = agent.predict(np.stack([obs[a] for a in live]), deterministic=True)
    obs, *_ = env.step(dict(zip(live, np.asarray(actions).reshape(len(live), 2), strict=True)))
    begins = env.world.contact_begins.copy()
    new = begins - prev
    prev = begins
    state = env.world.state()
    proj = env.track.project(state[:, :2])
    for i in np.nonzero(new[:, 1] + new[:, 2])[0]:
        speed = float(np.hypot(state[i, 3], state[i, 4]))
        events.append(
            (
                env.steps,
                int(i),
                int(new[i, 1]),
                int(new[i, 2]),
                round(float(proj[i, 0]), 1),
                round(float(proj[i, 1]), 2),
                round(speed, 1),
            )
        )
print("events", len(events), "outer", sum(e[2] for e in events), "inner", sum(e[3] for e in events))
for e in events[:40]:
    print(e)
