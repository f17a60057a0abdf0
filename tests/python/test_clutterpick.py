"""The Python module against the command-line program: the same scene and seed give the same
frames, perception, decisions, episodes and error messages."""

import json
import os
import pathlib
import struct
import subprocess
import tempfile
import unittest
import zlib

import numpy as np

import clutterpick as cp

SOURCE = pathlib.Path(os.environ["CLUTTERPICK_SOURCE_DIR"])
CLI = os.environ["CLUTTERPICK_CLI"]
SCENES = SOURCE / "scenes"


def cli(*args):
    """Runs the program; returns (exit status, stdout, stderr)."""
    done = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


def read_png_grey16(path):
    """A 16-bit greyscale PNG as a NumPy array: an independent reader (zlib and the PNG
    specification's five filters), not the library that wrote it."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, width, height = 8, b"", 0, 0
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (16, 0), "not 16-bit grey"
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    raw = zlib.decompress(idat)
    stride, bpp = 2 * width, 2
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            left = line[x - bpp] if x >= bpp else 0
            up = previous[x]
            corner = previous[x - bpp] if x >= bpp else 0
            if kind == 1:
                line[x] = (line[x] + left) & 255
            elif kind == 2:
                line[x] = (line[x] + up) & 255
            elif kind == 3:
                line[x] = (line[x] + (left + up) // 2) & 255
            elif kind == 4:
                p = left + up - corner
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                line[x] = (line[x] + (left if pa <= pb and pa <= pc else up if pb <= pc else corner)) & 255
        rows.append(bytes(line))
        previous = line
    return np.frombuffer(b"".join(rows), dtype=">u2").reshape(height, width).astype(np.int64)


class WorldTest(unittest.TestCase):
    def test_render_matches_observes_depth_image_pixel_for_pixel(self):
        scene = cp.load_scene(SCENES / "pattern03.json")
        world = cp.World(scene)
        world.settle()
        depth, rgb = world.render(seed=3)
        self.assertEqual(depth.shape, (480, 640))
        self.assertEqual(depth.dtype, np.float32)
        self.assertEqual(rgb.shape, (480, 640, 3))
        self.assertEqual(rgb.dtype, np.uint8)
        with tempfile.TemporaryDirectory() as out:
            status, _, err = cli("observe", SCENES / "pattern03.json", "--seed", 3, "--out", out)
            self.assertEqual(status, 0, err)
            written = read_png_grey16(pathlib.Path(out) / "depth.png")
            observation = json.loads((pathlib.Path(out) / "observation.json").read_text())
        millimetres = np.clip(np.round(1000.0 * depth.astype(np.float64)), 0, 65535)
        np.testing.assert_array_equal(millimetres.astype(np.int64), written)
        # Perception on the arrays sees what observe saw.
        seen = cp.perceive(depth, rgb, world.intrinsics, cp.target_size(scene),
                           world.noise_sigma_at_1m_m, world.ids)
        self.assertEqual(seen.observation, observation)
        self.assertAlmostEqual(seen.occlusion, observation["target"]["occlusion"], places=4)

    def test_actions_do_what_simulate_does(self):
        actions = ["slide 12 0.03 b1", "remove b1", "grasp"]
        world = cp.World(cp.load_scene(SCENES / "pattern02.json"))
        world.settle()
        done = [world.do(a) for a in actions]
        status, out, err = cli("simulate", SCENES / "pattern02.json", "--json",
                               *sum((["--do", a] for a in actions), []))
        self.assertEqual(status, 0, err)
        steps = json.loads(out)["steps"]
        for mine, theirs in zip(done, steps):
            self.assertEqual(mine["ok"], theirs["ok"])
            self.assertEqual(mine["collapse"], theirs["collapse"])
            for box, moved in theirs["translation_m"].items():
                self.assertAlmostEqual(mine["translation_m"][box], moved, delta=6e-6)
        target = world.state()[0]
        self.assertTrue(target["removed"])
        self.assertIsNone(target["pos_m"])


class AgentTest(unittest.TestCase):
    def test_an_agent_fed_render_decides_exactly_as_plan(self):
        for name, seed in (("pattern05.json", 2), ("sceneA_004.json", 7)):
            scene = cp.load_scene(SCENES / name)
            world = cp.World(scene)
            world.settle()
            depth, rgb = world.render(seed=seed)
            agent = cp.Agent(cp.target_size(scene), sims=200, seed=seed, ids=world.ids)
            agent.observe(depth, rgb)
            decision = agent.decide()
            status, out, err = cli("plan", SCENES / name, "--sims", 200, "--seed", seed, "--json")
            self.assertEqual(status, 0, err)
            plan = json.loads(out)
            self.assertEqual(decision["action"], plan["action"], name)
            self.assertEqual(decision["do"], plan["do"], name)
            self.assertEqual(decision["model_calls"], plan["model_calls"], name)
            self.assertEqual([(a["action"], a["visits"]) for a in decision["root"]],
                             [(a["action"], a["visits"]) for a in plan["root"]], name)
            for mine, theirs in zip(decision["root"], plan["root"]):
                self.assertAlmostEqual(mine["value"], theirs["value"], delta=5e-4)
            self.assertAlmostEqual(agent.perception.occlusion, plan["occlusion"], delta=5e-4)

    def test_an_agent_carries_an_episode_through_and_run_episode_is_run(self):
        scene = cp.load_scene(SCENES / "sceneA_001.json")
        world = cp.World(scene)
        world.settle()
        agent = cp.Agent(cp.target_size(scene), sims=100, seed=4, ids=world.ids)
        dos = []
        for step in range(10):
            depth, rgb = world.render(seed=4, step=step)
            agent.observe(depth, rgb)
            decision = agent.decide()
            result = world.do(decision["do"])
            while result["rejected"]:  # planned again without it, as an episode does
                agent.refused()
                decision = agent.decide()
                result = world.do(decision["do"])
            dos.append(decision["do"])
            if decision["action"] == "grasp":
                break
            agent.record(result["ok"])
        episode = cp.run_episode(SCENES / "sceneA_001.json", sims=100, seed=4)
        status, out, err = cli("run", SCENES / "sceneA_001.json", "--sims", 100, "--seed", 4,
                               "--json")
        self.assertEqual(status, 0, err)
        run = json.loads(out)
        for document in (episode, run):
            for step in document["steps"]:
                step.pop("plan_ms")
        self.assertEqual(episode, run)
        self.assertEqual(dos, [step["do"] for step in run["steps"]])
        self.assertTrue(world.state()[0]["removed"])


class SceneTest(unittest.TestCase):
    def test_an_invalid_scene_raises_the_message_the_program_prints(self):
        with tempfile.TemporaryDirectory() as folder:
            bad = pathlib.Path(folder) / "bad.json"
            scene = cp.load_scene(SCENES / "pattern02.json")
            scene["objects"][1]["size"][1] = -0.1
            bad.write_text(json.dumps(scene))
            with self.assertRaises(cp.InputError) as caught:
                cp.load_scene(bad)
            status, out, err = cli("validate", bad)
            self.assertEqual(status, 2)
            self.assertEqual(out, "")
            self.assertEqual(err, f"clutterpick: {caught.exception}\n")
            self.assertEqual(caught.exception.path, "objects[1].size[1]")
            self.assertIsInstance(caught.exception, ValueError)
            # Unstable: the same message from validate_scene as from validate.
            tipping = cp.load_scene(SCENES / "pattern02.json")
            tipping["objects"][1]["pos"] = [0.11, 0.0, 0.05]
            unstable = pathlib.Path(folder) / "unstable.json"
            unstable.write_text(json.dumps(tipping))
            status, _, err = cli("validate", unstable)
            self.assertEqual(status, 2)
            with self.assertRaises(cp.InputError) as caught:
                cp.validate_scene(tipping, str(unstable))
            self.assertEqual(err, f"clutterpick: {caught.exception}\n")

    def test_generated_scenes_are_the_programs_and_round_trip(self):
        with tempfile.TemporaryDirectory() as folder:
            status, _, err = cli("generate", "random", "--count", 1, "--seed", 5, "--out", folder)
            self.assertEqual(status, 0, err)
            written = cp.load_scene(pathlib.Path(folder) / "pile_001.json")
            self.assertEqual(cp.generate_scene("random", 5, "pile_001"), written)
            path = pathlib.Path(folder) / "again.json"
            cp.save_scene(written, str(path))
            self.assertEqual(cp.load_scene(path), written)
        self.assertTrue(cp.validate_scene(written).startswith("ok, stable"))


if __name__ == "__main__":
    unittest.main()
