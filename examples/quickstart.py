"""clutterpick in a minute: load a pattern, render it, perceive it and plan one action.

Run from the repository after `make` (or with an installed clutterpick on the path):
    python3 examples/quickstart.py
"""

import pathlib
import sys

# The build tree's package, when run from a clone.
ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "build" / "python"))

import clutterpick as cp  # noqa: E402

scene = cp.load_scene(cp.data_dir() / "scenes" / "pattern05.json")
world = cp.World(scene)
print(f"{scene['name']}: {len(scene['objects'])} boxes, target {scene['target']!r};",
      "settled:", "stable" if world.settle()["stable"] else "unstable")

depth, rgb = world.render(seed=0)  # float32 metres, uint8 colours, as a real camera gives them
print(f"camera frame {depth.shape[1]} x {depth.shape[0]}, nearest {depth[depth > 0].min():.3f} m")

seen = cp.perceive(depth, rgb, world.intrinsics, cp.target_size(scene),
                   world.noise_sigma_at_1m_m, world.ids)
print(f"perception: {len(seen.observation['boxes'])} boxes seen; target occlusion "
      f"{seen.occlusion:.3f}, graspability {seen.graspability:.2f}")

agent = cp.Agent(cp.target_size(scene), sims=300, seed=0, ids=world.ids)
agent.observe(depth, rgb)
decision = agent.decide()
print(f"plan: {decision['action']} (value {decision['value']:.2f}, "
      f"{decision['simulations']} simulations in {decision['plan_ms']:.0f} ms)")
result = world.do(decision["do"])
print("world:", "done" if result["ok"] else f"not done: {result['reason']}",
      f"(other boxes moved {1000 * result['moving_amount_m']:.1f} mm)")
