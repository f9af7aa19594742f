"""The figures `launch/bench.py` prints, one module per kind: stepping (the physics and the
environments), update (PPO's update alone), training (actors and end-to-end training) and peers
(other libraries beside rlff). Each measures rlff through its public calls only; `report` holds
what every figure shares (the JSON line, the CPU steal reading, key=value settings)."""
