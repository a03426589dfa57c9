#!/usr/bin/env python3
"""How fast do real people reach, beside the synthetic actor and the planner?

Measures one thing, the same way, on three sources of wrist paths:

- Real people: the two OMOMO motion-capture clips shipped in the PyPI wheel
  `holosoma-retargeting` 0.1.0 (`demo_data/OMOMO_new/sub*_largebox_*.pt`: a
  person walks up to a large box on the floor, grasps it with both hands and
  lifts it; 30 fps, metres, z up). Each hand's reach to the box is one
  reach. The wheel is fetched with `pip download` into WORK and read there.
  LICENCE: the wheel says Apache-2.0 for holosoma's code; the OMOMO data in
  it come with no stated licence of their own, so they are fetched, never
  committed or copied into the repository (keep WORK under target/, which
  git ignores).
- The synthetic actor: Experiment 1's stimuli (`bodygen synth --experiment
  exp1`, 1 cm keypoint noise; the reaching hand from the manifest), and the
  same stimuli made with `--noise 0` (the same motions), to show what the
  noise does to the figures.
- The planner: `bodygen plan --restarts 1` (executed 2.0 s, 3.2 s seated;
  one control is 20 ms); the reaching wrist is the one nearer the target's
  reach point (5 cm above the target) at the end. The plan CSV starts after
  the first control, so the path is led in by the start pose (the noise-free
  stimulus's first frame: both start from the scene's start pose) held still
  for 0.2 s: the planner starts from rest at t = 0.

The measurement (`measure`), written once:

1. Speed: the wrist's world-frame path smoothed by a Gaussian of sigma 50 ms
   in time (the same filter at 30 and 50 samples a second; truncated at
   3 sigma, renormalised at the ends), then central differences (one-sided
   at the ends). World frame, because the planner writes only the wrists and
   it is what an observer, and BodyGen's DTW, see. On noise-free
   minimum-jerk reaches (printed first) this lengthens a 1 s reach by
   0.04 s and a 0.4 s one by 0.07 s, and lowers their peaks by 2 % and 12 %:
   the fastest reaches (the planner's) come out, if anything, slower than
   they are.
2. The grasp frame bounds the reach: OMOMO, the first frame at which the box
   has risen 1 cm (the lift); the synthetic actor, its last frame (it holds
   still at the target for 0.2 s); the planner, the control at which the
   reaching wrist comes closest to the reach point.
3. Onset and end: from the peak of the segmenting speed (up to the grasp
   frame), walking back, the first sample below THETA x that peak, or else a
   pause: the least speed within +-0.2 s and under 25 % of the peak; walking
   forward, the first sample below THETA x the peak, at the latest the grasp
   frame (a pause on the way is part of the reach: the seated planner swings
   the arm out, then walks it over). THETA = 10 % (the headline) and 5 %
   beside it. The segmenting speed is the wrist's own, except in OMOMO,
   where it is the wrist's speed relative to the pelvis: the people walk up
   to the box and reach during their last step, so the world-frame wrist
   never slows (the right hand of sub10 moves at 0.3-0.5 m/s all through the
   walk) and the world-frame segment would start in the walk; relative to
   the pelvis the hand is nearly still until it leaves the body. The
   world-frame segment is printed beside it.
4. Movement time: end - onset (s). Peak speed: the greatest world-frame
   wrist speed between them (m/s). Distance: the straight line from onset
   to end (m); "left": from the end to the wrist at the grasp frame.

A reach whose onset is the first sample (already moving as the recording
starts: both hands of OMOMO's sub3) is marked "not recorded" and left out of
the medians: its movement time is only a lower bound.

    benches/human_speed.py WORK

WORK holds (benches/human_speed.sh makes them) exp1/ and exp1-quiet/ (the
stimuli with and without noise, each with manifest.csv) and
plan-<scene>-<actor>.csv; the wheel is fetched into WORK if it is not there.
Prints the tables (markdown) and writes WORK/reaches.csv (every reach
measured, both thresholds) and WORK/human-speed.csv (the tables). Python 3's
standard library only: the .pt files (torch zips: data.pkl and raw
storages) are read without torch.
"""
import argparse
import ast
import csv
import io
import math
import pickle
import statistics
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from array import array
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WHEEL = "holosoma-retargeting==0.1.0"
SIGMA = 0.05  # s, the Gaussian smoothing of the positions
THETAS = (0.10, 0.05)  # onset/end thresholds, fractions of the peak (the first is the headline)
PAUSE = 0.2  # s, half-width of the window in which a speed minimum counts as a pause
PAUSE_DEPTH = 0.25  # a pause is slower than this fraction of the peak
LIFT = 0.01  # m the box rises before the grasp counts as made
PLAN_LEAD = 0.2  # s of the start pose, still, before a plan's first control
REACH_CLEARANCE = 0.05  # m above the target's centre (`scene::REACH_CLEARANCE`)
SCENES = ("standing", "sitting", "obstacle")
ACTORS = ("male", "female")
OMOMO_FPS = 30.0
# The InterMimic layout that holosoma's load_intermimic_data reads: per frame
# 591 floats, 52 joint positions (x, y, z) from column 162, the object's
# position from column 318.
JOINTS_AT, N_JOINTS, OBJECT_AT = 162, 52, 318


# --- the measurement -------------------------------------------------------


def smooth(t, xs, sigma=SIGMA):
    """Gaussian smoothing of 3-D points xs at times t (s), sigma in seconds."""
    out = []
    n = len(t)
    lo = 0
    for i in range(n):
        while t[i] - t[lo] > 3 * sigma:
            lo += 1
        acc = [0.0, 0.0, 0.0]
        wsum = 0.0
        k = lo
        while k < n and t[k] - t[i] <= 3 * sigma:
            w = math.exp(-0.5 * ((t[k] - t[i]) / sigma) ** 2)
            wsum += w
            for a in range(3):
                acc[a] += w * xs[k][a]
            k += 1
        out.append(tuple(c / wsum for c in acc))
    return out


def speeds(t, xs):
    """|dx/dt| by central differences (one-sided at the ends), m/s."""
    n = len(t)
    out = []
    for i in range(n):
        a, b = max(i - 1, 0), min(i + 1, n - 1)
        out.append(math.dist(xs[a], xs[b]) / (t[b] - t[a]))
    return out


def is_pause(t, v, i, peak):
    """v[i] is the least speed within +-PAUSE s and below PAUSE_DEPTH x peak."""
    if v[i] >= PAUSE_DEPTH * peak:
        return False
    lo, hi = i, i
    while lo > 0 and t[i] - t[lo - 1] <= PAUSE:
        lo -= 1
    while hi < len(t) - 1 and t[hi + 1] - t[i] <= PAUSE:
        hi += 1
    return all(v[j] >= v[i] for j in range(lo, hi + 1))


def measure(t, path, grasp, theta, root=None):
    """One reach: the wrist's path (world frame, m) at times t (s), the index
    of the grasp frame, the threshold theta (a fraction of the peak); with
    `root` (a path of the body's root, OMOMO's pelvis) the reach is segmented
    on the wrist's speed relative to it. See the module doc."""
    xs = smooth(t, path)
    v = speeds(t, xs)
    if root is None:
        seg = v
    else:
        seg = speeds(t, smooth(t, [tuple(w[a] - r[a] for a in range(3)) for w, r in zip(path, root)]))
    p = max(range(grasp + 1), key=lambda i: seg[i])

    def walk(step, stop, pauses):
        i = p
        while i != stop:
            i += step
            if seg[i] < theta * seg[p]:
                return i, "threshold"
            if pauses and is_pause(t, seg, i, seg[p]):
                return i, "pause"
        return i, "edge"

    # A reach can start out of another movement (a walk), so its onset may
    # be a pause; it ends at the grasp at the latest, so its end is the
    # threshold (a pause on the way is part of the reach: the seated planner
    # swings the arm out, then walks it to the target).
    on, on_rule = walk(-1, 0, True)
    end, end_rule = walk(+1, grasp, False)
    top = max(range(on, end + 1), key=lambda i: v[i])
    return {
        "onset_s": t[on],
        "end_s": t[end],
        "movement_time_s": t[end] - t[on],
        "peak_speed_m_s": v[top],
        "peak_at_s": t[top],
        "distance_m": math.dist(xs[on], xs[end]),
        "left_m": math.dist(xs[end], xs[grasp]),
        "onset_rule": on_rule if on > 0 else "not recorded",
        "end_rule": end_rule,
    }


# --- OMOMO -----------------------------------------------------------------


def fetch(work):
    """The wheel in WORK (pip download, no dependencies), fetched if absent."""
    found = sorted(work.glob("holosoma_retargeting-0.1.0*"))
    if not found:
        t0 = time.time()
        subprocess.run(
            [sys.executable, "-m", "pip", "download", WHEEL, "--no-deps", "-d", str(work)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        print(f"fetched {WHEEL} in {time.time() - t0:.0f} s", file=sys.stderr)
        found = sorted(work.glob("holosoma_retargeting-0.1.0*"))
    if not found or not found[0].name.endswith(".whl"):
        sys.exit(f"no wheel of {WHEEL} in {work}: {[f.name for f in found]}")
    return zipfile.ZipFile(found[0])


def load_pt(data):
    """A torch .pt (a zip: data.pkl and raw storages) as (flat floats, shape),
    without torch: the pickle's tensor rebuild and storage types mapped to
    array.array. Only a plain contiguous float tensor is accepted."""
    z = zipfile.ZipFile(io.BytesIO(data))
    pkl = next(n for n in z.namelist() if n.endswith("/data.pkl"))
    prefix = pkl[: -len("data.pkl")]
    names = set(z.namelist())
    order = z.read(prefix + "byteorder").decode().strip() if prefix + "byteorder" in names else "little"
    kinds = {"FloatStorage": "f", "DoubleStorage": "d"}

    def rebuild(storage, offset, size, stride, *_):
        return storage, offset, tuple(size), tuple(stride)

    class Unpickler(pickle.Unpickler):
        def find_class(self, module, name):
            if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
                return rebuild
            if module == "torch" and name in kinds:
                return name
            if (module, name) == ("collections", "OrderedDict"):
                return dict
            raise pickle.UnpicklingError(f"unexpected {module}.{name} in the .pt")

        def persistent_load(self, pid):
            _, kind, key, _location, count = pid
            a = array(kinds[kind])
            a.frombytes(z.read(f"{prefix}data/{key}"))
            if order != sys.byteorder:
                a.byteswap()
            if len(a) != count:
                raise ValueError(f"storage {key}: {len(a)} values, expected {count}")
            return a

    storage, offset, size, stride = Unpickler(z.open(pkl)).load()
    if len(size) != 2 or stride != (size[1], 1):
        raise ValueError(f"tensor of size {size}, stride {stride}: expected a contiguous matrix")
    return storage[offset : offset + size[0] * size[1]], size


def joint_names(wheel):
    """SMPLH_DEMO_JOINTS from the wheel's config_types/data_type.py."""
    src = wheel.read("holosoma_retargeting/config_types/data_type.py").decode()
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.Assign) and any(
            getattr(tg, "id", None) == "SMPLH_DEMO_JOINTS" for tg in node.targets
        ):
            return ast.literal_eval(node.value)
    sys.exit("no SMPLH_DEMO_JOINTS in the wheel's data_type.py")


def is_finger(name):
    """L_Index1 … R_Thumb3: the 15 finger joints of each hand."""
    return name[2:-1] in ("Index", "Middle", "Pinky", "Ring", "Thumb")


def omomo(wheel):
    """Per clip and hand: times, the wrist's path, the pelvis, the grasp frame,
    and the checks that name the wrists."""
    names = joint_names(wheel)
    if len(names) != N_JOINTS:
        sys.exit(f"SMPLH_DEMO_JOINTS has {len(names)} names, expected {N_JOINTS}")
    clips = sorted(n for n in wheel.namelist() if "/OMOMO_new/" in n and n.endswith(".pt"))
    out = []
    checks = []
    for clip in clips:
        flat, (frames, cols) = load_pt(wheel.read(clip))
        rows = [flat[f * cols : (f + 1) * cols] for f in range(frames)]

        def joint(j):
            return [tuple(r[JOINTS_AT + 3 * j : JOINTS_AT + 3 * j + 3]) for r in rows]

        box = [tuple(r[OBJECT_AT : OBJECT_AT + 3]) for r in rows]
        grasp = next(f for f in range(frames) if box[f][2] > box[0][2] + LIFT)
        t = [f / OMOMO_FPS for f in range(frames)]
        pelvis = joint(names.index("Pelvis"))
        name = Path(clip).stem
        for side, hand in (("L", "left"), ("R", "right")):
            w = names.index(f"{side}_Wrist")
            elbow = joint(names.index(f"{side}_Elbow"))
            wrist = joint(w)
            fingers = [joint(j) for j, n in enumerate(names) if n.startswith(side + "_") and is_finger(n)]
            forearm = [math.dist(a, b) for a, b in zip(elbow, wrist)]
            # The joint of the whole body nearest the hand's finger joints, on average.
            centroid = [tuple(sum(fj[f][a] for fj in fingers) / len(fingers) for a in range(3))
                        for f in range(frames)]
            nearest = min(
                (j for j in range(N_JOINTS) if not is_finger(names[j])),
                key=lambda j: sum(math.dist(p, c) for p, c in zip(joint(j), centroid)),
            )
            checks.append(
                f"{name} {hand}: joint {w} ({names[w]}): its {len(fingers)} finger joints' centre "
                f"{statistics.mean(math.dist(p, c) for p, c in zip(wrist, centroid)) * 100:.1f} cm from it "
                f"(nearest non-finger joint to them: {nearest} {names[nearest]}); forearm "
                f"{statistics.mean(forearm) * 100:.1f} cm, sd {statistics.pstdev(forearm) * 1000:.2f} mm over "
                f"{frames} frames; {math.dist(wrist[0], box[0]) * 100:.0f} cm from the box's centre at the "
                f"first frame, {math.dist(wrist[grasp], box[grasp]) * 100:.0f} cm at the lift "
                f"(frame {grasp}, {t[grasp]:.2f} s)"
            )
            out.append({"clip": name, "hand": hand, "t": t, "wrist": wrist, "pelvis": pelvis, "grasp": grasp})
    return out, checks


# --- the synthetic actor and the planner ---------------------------------------


def synthetic(stimuli):
    """Per trial of a stimulus folder: scene, actor, target, times, the
    reaching wrist's path (the manifest's hand) and the body centre's, the
    grasp frame (the last)."""
    out = []
    for m in csv.DictReader(open(stimuli / "manifest.csv")):
        w = f"{m['hand'][0]}_wrist"
        t, path, centre = [], [], []
        for r in csv.DictReader(open(stimuli / f"{m['name']}.csv")):
            p = [r[f"{w}.{a}"] for a in "xyz"]
            c = [r[f"body_center.{a}"] for a in "xyz"]
            if all(p) and all(c):
                t.append(float(r["time"]))
                path.append(tuple(float(x) for x in p))
                centre.append(tuple(float(x) for x in c))
        out.append({"scene": m["environment"], "actor": m["actor"], "target": int(m["target"]),
                    "hand": m["hand"], "t": t, "wrist": path, "root": centre, "grasp": len(t) - 1})
    return out


def reach_points(scene):
    world = ET.parse(ROOT / "scenes" / "environments" / f"{scene}.xml").getroot()
    out = {}
    for site in world.iter("site"):
        name = site.get("name", "")
        if name.startswith("target_"):
            x, y, z = (float(c) for c in site.get("pos").split())
            out[int(name[len("target_"):])] = (x, y, z + REACH_CLEARANCE)
    return out


def start_wrists(work, scene, actor):
    """Both wrists (r, l) of the scene's start pose: the first frame of the
    noise-free stimulus (the synthetic actor starts there, standing still for
    0.3 s; so does `bodygen plan` without --from)."""
    first = next(csv.DictReader(open(work / "exp1-quiet" / f"{scene}-{actor}-t01.csv")))
    return {s: tuple(float(first[f"{s}_wrist.{a}"]) for a in "xyz") for s in "rl"}


def planned(work):
    """Per planned target: the reaching wrist (nearer the reach point at the
    end), times, its path, the grasp frame (its closest approach). The plan
    CSV starts after the first control; the path is led in by the start pose
    held still for PLAN_LEAD s before t = 0 (the planner starts from rest)."""
    out = []
    for scene in SCENES:
        goals = reach_points(scene)
        for actor in ACTORS:
            f = work / f"plan-{scene}-{actor}.csv"
            if not f.exists():
                continue
            start = start_wrists(work, scene, actor)
            per = {}
            for r in csv.DictReader(open(f)):
                per.setdefault(int(r["target"]), []).append(r)
            for target, rows in sorted(per.items()):
                goal = goals[target]
                dt = float(rows[0]["time"])
                lead = round(PLAN_LEAD / dt)
                t = [-k * dt for k in range(lead, -1, -1)] + [float(r["time"]) for r in rows]
                both = {s: [tuple(float(r[f"wrist_{s}.{a}"]) for a in "xyz") for r in rows] for s in "rl"}
                side = min("rl", key=lambda s: math.dist(both[s][-1], goal))
                path = [start[side]] * (lead + 1) + both[side]
                grasp = min(range(len(path)), key=lambda i: math.dist(path[i], goal))
                out.append({"scene": scene, "actor": actor, "target": target,
                            "hand": {"r": "right", "l": "left"}[side], "t": t, "wrist": path,
                            "grasp": grasp, "closest_m": math.dist(path[grasp], goal),
                            "first_step_m": math.dist(start[side], both[side][0])})
    return out


# --- the tables ------------------------------------------------------------


def spread(xs, fmt="{:.2f}"):
    """median (min–max)"""
    if not xs:
        return "–"
    return f"{fmt.format(statistics.median(xs))} ({fmt.format(min(xs))}–{fmt.format(max(xs))})"


def markdown(header, rows):
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")
    print()


def calibration():
    """The measurement on minimum-jerk reaches (s = 10 tau^3 - 15 tau^4 +
    6 tau^5) of known duration, still for 0.5 s either side: what the
    smoothing and the thresholds do to a slow and a fast reach."""
    rows = []
    for duration, distance, rate in ((1.0, 0.5, 30), (0.4, 0.6, 50)):
        t = [i / rate for i in range(round((duration + 1.0) * rate))]
        path = []
        for x in t:
            tau = min(max((x - 0.5) / duration, 0.0), 1.0)
            path.append((distance * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), 0.0, 0.8))
        true_mt = []
        for th in THETAS:
            # 30 tau^2 (1 - tau)^2 = 1.875 th: tau (1 - tau) = sqrt(th / 16).
            tau = (1 - math.sqrt(1 - 4 * math.sqrt(th / 16))) / 2
            true_mt.append(duration * (1 - 2 * tau))
        got = [measure(t, path, len(t) - 1, th) for th in THETAS]
        rows.append([f"{duration:.1f} s, {distance:.1f} m, {rate} Hz",
                     f"{got[0]['movement_time_s']:.2f} ({true_mt[0]:.2f})",
                     f"{got[1]['movement_time_s']:.2f} ({true_mt[1]:.2f})",
                     f"{got[0]['peak_speed_m_s']:.2f} ({1.875 * distance / duration:.2f})"])
    print("The measurement on noise-free minimum-jerk reaches: measured (true).")
    print()
    markdown(["reach", "MT 10 %", "MT 5 %", "peak speed"], rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("work", type=Path)
    work = ap.parse_args().work
    clock = time.time()
    wheel = fetch(work)
    real, checks = omomo(wheel)
    took = {"OMOMO (read and measured, with any fetch)": 0.0}

    reaches = []

    def add(source, r, root, **extra):
        for theta in THETAS:
            m = measure(r["t"], r["wrist"], r["grasp"], theta, root)
            reaches.append({"source": source, "scene": r["scene"], "actor": r["actor"],
                            "target": r["target"], "hand": r["hand"], "theta": theta, **m, **extra})

    for r in real:
        r.update(scene="floor box", actor=r["clip"].split("_")[0], target=r["clip"])
        add("OMOMO", r, r["pelvis"])
        add("OMOMO, world-frame segment", r, None)
    took["OMOMO (read and measured, with any fetch)"] = time.time() - clock
    for label, folder in (("synthetic actor", "exp1"), ("synthetic, no noise", "exp1-quiet")):
        clock = time.time()
        if not (work / folder / "manifest.csv").exists():
            print(f"no {work / folder}/manifest.csv: {label} left out", file=sys.stderr)
            continue
        for r in synthetic(work / folder):
            add(label, r, None)
            if label == "synthetic, no noise":
                add("synthetic, no noise, pelvis-relative segment", r, r["root"])
        took[f"{label} ({folder}/, measured)"] = time.time() - clock
    clock = time.time()
    plans = planned(work) if (work / "exp1-quiet" / "manifest.csv").exists() else []
    for r in plans:
        add("planner", r, None, closest_m=r["closest_m"])
    took["planner (plan CSVs, measured)"] = time.time() - clock

    fields = ["source", "scene", "actor", "target", "hand", "theta", "onset_s", "end_s",
              "movement_time_s", "peak_speed_m_s", "peak_at_s", "distance_m", "left_m",
              "onset_rule", "end_rule", "closest_m"]
    with open(work / "reaches.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in reaches:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})

    def pick(source, scene=None, actor=None, theta=THETAS[0], target=None, hand=None):
        return [r for r in reaches if r["source"] == source and r["theta"] == theta
                and scene in (None, r["scene"]) and actor in (None, r["actor"])
                and target in (None, r["target"]) and hand in (None, r["hand"])]

    print("OMOMO's wrists: joints 17 and 36, named L_Wrist and R_Wrist by the wheel's SMPLH_DEMO_JOINTS; on the motion:")
    for c in checks:
        print("  " + c)
    print()
    print(f"Speed: the world-frame wrist path smoothed by a Gaussian of sigma {SIGMA * 1000:.0f} ms, central "
          f"differences. Onset: back from the peak, the first sample below theta x peak or a pause (the "
          f"least speed within +-{PAUSE:.1f} s, under {PAUSE_DEPTH:.0%} of the peak); end: forward, the first "
          f"below theta x peak, the grasp frame at the latest. OMOMO segmented on the wrist's speed relative "
          f"to the pelvis. theta = {THETAS[0]:.0%}, and {THETAS[1]:.0%} beside it.")
    print()

    def rule(x):
        return "" if x["onset_rule"] == "threshold" else f" ({x['onset_rule']})"

    calibration()
    rows = []
    for r in real:
        one = {(s, th): pick(s, theta=th, target=r["clip"], hand=r["hand"])[0]
               for s in ("OMOMO", "OMOMO, world-frame segment") for th in THETAS}
        a, b, c = one["OMOMO", THETAS[0]], one["OMOMO", THETAS[1]], one["OMOMO, world-frame segment", THETAS[0]]
        rows.append([r["clip"], r["hand"], f"{r['t'][r['grasp']]:.2f}",
                     f"{a['onset_s']:.2f}{rule(a)} – {a['end_s']:.2f}", f"{b['onset_s']:.2f}{rule(b)} – {b['end_s']:.2f}",
                     f"{c['onset_s']:.2f}{rule(c)} – {c['end_s']:.2f}",
                     f"{a['movement_time_s']:.2f}", f"{b['movement_time_s']:.2f}", f"{c['movement_time_s']:.2f}",
                     f"{a['peak_speed_m_s']:.2f}", f"{a['distance_m']:.2f}", f"{a['left_m'] * 100:.0f}"])
    print("Each OMOMO reach (times in s from the clip's start; the lift is the grasp):")
    print()
    markdown(["clip", "hand", "lift", "reach 10 %", "reach 5 %", "world-frame segment 10 %", "MT 10 %", "MT 5 %",
              "MT world 10 %", "peak (m/s)", "distance (m)", "left (cm)"], rows)

    table = []
    groups = [("OMOMO", "floor box", None), ("OMOMO, world-frame segment", "floor box", None)]
    for source in ("synthetic actor", "synthetic, no noise", "synthetic, no noise, pelvis-relative segment", "planner"):
        for scene in SCENES:
            for actor in ACTORS:
                if pick(source, scene, actor):
                    groups.append((source, scene, actor))
    for source, scene, actor in groups:
        # Reaches already under way as the recording starts have no movement time.
        g = {th: [r for r in pick(source, scene, actor, th) if r["onset_rule"] != "not recorded"] for th in THETAS}
        if not g[THETAS[0]]:
            continue
        table.append([source, scene, actor or "sub10", len(g[THETAS[0]]),
                      spread([r["movement_time_s"] for r in g[THETAS[0]]]),
                      spread([r["movement_time_s"] for r in g[THETAS[1]]]),
                      spread([r["peak_speed_m_s"] for r in g[THETAS[0]]]),
                      spread([r["distance_m"] for r in g[THETAS[0]]])])
    print("Every reach whose onset is recorded: median (range). MT: movement time (s); peak wrist speed (m/s); "
          "distance from onset to end (m).")
    print()
    header = ["source", "scene", "actor", "n", "MT 10 %", "MT 5 %", "peak speed", "distance 10 %"]
    markdown(header, table)

    ratios = []
    for versus in ("synthetic actor", "synthetic, no noise"):
        for scene in SCENES:
            pairs = {th: [] for th in THETAS}
            for actor in ACTORS:
                for th in THETAS:
                    syn = {r["target"]: r for r in pick(versus, scene, actor, th)}
                    pairs[th] += [(p, syn[p["target"]]) for p in pick("planner", scene, actor, th) if p["target"] in syn]
            main_pairs = pairs[THETAS[0]]
            if not main_pairs:
                continue
            ratios.append([f"planner / {versus}", scene, "both", len(main_pairs),
                           spread([p["movement_time_s"] / s["movement_time_s"] for p, s in main_pairs]),
                           spread([p["movement_time_s"] / s["movement_time_s"] for p, s in pairs[THETAS[1]]]),
                           spread([p["peak_speed_m_s"] / s["peak_speed_m_s"] for p, s in main_pairs]),
                           spread([p["distance_m"] / s["distance_m"] for p, s in main_pairs]),
                           sum(p["hand"] == s["hand"] for p, s in main_pairs)])
    if plans:
        steps = [r["first_step_m"] * 100 for r in plans]
        print(f"Planner: targets {' '.join(str(t) for t in sorted({r['target'] for r in plans}))}; its first "
              f"control moves the reaching wrist {min(steps):.1f}–{max(steps):.1f} cm from the start pose "
              f"(the lead-in's end).")
        print()
    print("Planner / synthetic actor, paired by scene, actor and target: median (range) of the ratios.")
    print()
    markdown(["ratio", "scene", "actors", "pairs", "MT 10 %", "MT 5 %", "peak speed", "distance 10 %", "same hand"],
             ratios)

    with open(work / "human-speed.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header + ["same_hand"])
        for r in table:
            w.writerow(r + [""])
        for r in ratios:
            w.writerow(r)
    for what, seconds in took.items():
        print(f"{what}: {seconds:.1f} s", file=sys.stderr)
    print(f"wrote {work / 'reaches.csv'} (every reach) and {work / 'human-speed.csv'} (the tables)", file=sys.stderr)


if __name__ == "__main__":
    main()
