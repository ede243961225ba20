import sys, numpy as np, racing
from benchmarks import agents
md = sys.argv[1]; agent = agents.make(sys.argv[2], "racing/Oval-v0", model_dir=md, seed=0)
env = racing.parallel_env(track="oval", laps=2, max_steps=1500, start_jitter=0.5)
obs, _ = env.reset(seed=7)
prev = np.zeros((5, 4), int); ev = []
while env.agents:
    live = list(env.agents); b = np.stack([obs[a] for a in live])
    act, _ = agent.predict(b, deterministic=True)
    obs, *_ = env.step(dict(zip(live, np.asarray(act).reshape(len(live), 2))))
    beg = env.world.contact_begins.copy(); d = beg - prev; prev = beg
    st = env.world.state(); proj = env.track.project(st[:, :2])
    for i in np.nonzero(d[:, 1] + d[:, 2])[0]:
        v = np.hypot(st[i, 3], st[i, 4]) if st.shape[1] > 4 else np.nan
        ev.append((env.steps, i, int(d[i, 1]), int(d[i, 2]), round(float(proj[i, 0]), 1), round(float(proj[i, 1]), 2), round(float(v), 1)))
print("events", len(ev), "outer", sum(e[2] for e in ev), "inner", sum(e[3] for e in ev))
for e in ev[:40]: print(e)
print("state cols", env.world.state().shape)
