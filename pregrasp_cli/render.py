"""Pictures of plans: a keyframe strip (PNG), an animation (GIF) and a contact sheet of a batch.

A plan is replayed kinematically in a fresh World built from the plan alone and drawn by pybullet's
TinyRenderer (headless, no shadows); Pillow adds labels, the final region F on the table, contacts
and their outward normals, projected with the camera's own view and projection matrices.

Keyframes, each present only when the plan has the section it needs:

``start``      the object at ``object.pose_initial`` (the placement centre if none), robot at home;
``contact``    the best adapted candidate's joints (``adapt``), its contacts;
``slide end``  the last slide waypoint (``slide``), F drawn, object at ``object_pose_final``;
``grasp``      ``grasp.joints`` with the object at ``grasp.object_pose``, contacts and normals;
``lift``       the last ``lift`` trajectory waypoint, else the palm raised by the lift height
               (arm IK), the object carried along when the lift test passed.

The camera looks from a fixed azimuth and elevation at the bounding sphere of the object, F and
the hand in every keyframe but the start, fitted to the field of view; one camera per plan. The
same plan gives the same bytes (no metadata, no timestamps).
"""

from __future__ import annotations

import io
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from pregrasp_cli import assets, hands
from pregrasp_cli.errors import InputError, PregraspError
from pregrasp_cli.geometry import invert, pose_to_matrix, transform_points
from pregrasp_cli.model import JointState, Pose, Scene

if TYPE_CHECKING:  # the pybullet boundary is imported only when a picture is made
    from pregrasp_cli.sim.camera import Camera

DEFAULT_SIZE = (320, 240)
MAX_GIF_FRAMES = 40
MIN_RADIUS = 0.12  # m: the smallest sphere the camera frames
KEY_MS, STEP_MS = 700, 90  # GIF frame durations
OBJECT_RGBA = (0.15, 0.45, 0.85, 1.0)
REGION_FILL, REGION_LINE = (255, 190, 0, 70), (255, 150, 0, 255)
CONTACT_RGB, NORMAL_RGB = (230, 30, 30), (255, 255, 255)
SUCCESS_RGB, FAILURE_RGB = (30, 170, 60), (210, 40, 40)
BORDER = 5  # px, contact-sheet tile border


@dataclass(frozen=True)
class Frame:
    """One picture of a plan: robot joints, object pose and overlays (world frame).

    ``joints`` None leaves the robot at home; ``region`` is a (k, 2) polygon on the table top;
    ``contacts`` holds (position (3,), normal (3,)) pairs; ``key`` marks keyframes.
    """

    label: str
    object_pose: np.ndarray  # (4, 4)
    joints: dict[str, float] | None = None
    region: np.ndarray | None = None
    contacts: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    key: bool = True
    fit_hand: bool = True  # include the hand in the camera's sphere


@dataclass
class Picture:
    """A rendered frame: (h, w, 3) uint8 ``rgb`` with overlays, (h, w) ``seg`` body ids, the object id."""

    rgb: np.ndarray
    seg: np.ndarray
    object_body: int
    label: str

    @property
    def object_pixels(self) -> int:
        return int(np.count_nonzero(self.seg == self.object_body))

    def image(self) -> Image.Image:
        return Image.fromarray(self.rgb, "RGB")


# ---------------------------------------------------------------------------------------------
# sizes and plan sections
# ---------------------------------------------------------------------------------------------


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` -> (width, height); InputError for anything else or sizes outside 16..4096."""
    parts = str(text).lower().replace(" ", "").split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise InputError(f"expected WIDTHxHEIGHT like 320x240, got {text!r}", field="--size") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise InputError(f"{w}x{h}: width and height must lie in 16..4096", field="--size")
    return w, h


def _pose(data, source: str, where: str) -> np.ndarray:
    return pose_to_matrix(Pose.from_dict(data, file=source, where=where))


def _joints(data, source: str, where: str) -> dict[str, float]:
    return JointState.from_dict(data, file=source, where=where).as_map()


def _contacts(items, source: str, where: str) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    out = []
    for i, c in enumerate(items or []):
        try:
            pos, nrm = np.asarray(c["position"], float).reshape(3), np.asarray(c["normal"], float).reshape(3)
        except (KeyError, TypeError, ValueError):
            raise InputError("expected {position: [x, y, z], normal: [nx, ny, nz]}", file=source,
                             field=f"{where}[{i}]") from None
        out.append((pos, nrm))
    return tuple(out)


def _region(slide: dict, source: str) -> np.ndarray | None:
    region = slide.get("final_region")
    poly = region.get("polygon") if isinstance(region, dict) else region
    if poly is None:
        return None
    try:
        arr = np.asarray(poly, dtype=float).reshape(-1, 2)
    except (TypeError, ValueError):
        raise InputError("expected a polygon of [x, y] points", file=source, field="slide.final_region") from None
    return arr if len(arr) >= 3 else None


def _best_candidate(plan: dict) -> tuple[int, dict] | None:
    """The adapt candidate the slide started from (``slide.candidate`` counts usable ones), else the best."""
    adapt = plan.get("adapt") or {}
    cands = adapt.get("candidates") or []
    usable = [k for k, c in enumerate(cands) if c.get("reachable", True) and c.get("joints")]
    k = (plan.get("slide") or {}).get("candidate")
    k = usable[k] if isinstance(k, int) and 0 <= k < len(usable) else adapt.get("best")
    k = k if k in usable else (usable[0] if usable else None)
    return None if k is None else (k, cands[k])


# ---------------------------------------------------------------------------------------------
# the replay world
# ---------------------------------------------------------------------------------------------


class PlanRenderer:
    """A World holding the plan's robot, table and object (visual only); use as a context manager.

    Parameters
    ----------
    plan : dict
        A pregrasp plan (any phase).
    source : str
        Name of the plan's file for error messages.
    """

    def __init__(self, plan: dict[str, Any], source: str = "plan"):
        from pregrasp_cli.sim import World
        from pregrasp_cli.sim.camera import add_visual_mesh

        self.plan, self.source = plan, source
        try:
            scene_data, obj_section, robot = plan["scene"], plan["object"], plan["robot"]
            mesh_path = obj_section["mesh"]
        except KeyError as exc:
            raise InputError("missing required field", file=source, field=str(exc.args[0])) from None
        self.scene = Scene.from_dict(scene_data, file=source, where="scene")
        self.obj = assets.load_object(mesh_path, mass=obj_section.get("mass"))
        hand_ref = robot.get("hand_ref") or robot.get("hand")
        hand = hands.load_hand(hand_ref) if hand_ref else None
        urdf = robot.get("urdf")
        if urdf and not Path(urdf).is_file():
            raise InputError(f"robot URDF not found: {urdf}", file=source, field="robot.urdf")
        self.world = World(self.scene, hand, robot_urdf=urdf or None)
        try:
            pose = obj_section.get("pose_initial")
            if pose is not None:
                self.T_initial = _pose(pose, source, "object.pose_initial")
                self.placed = True
            else:  # a classify plan: show the object at the placement centre
                cx, cy = self.scene.placement.center
                self.T_initial = pose_to_matrix(assets.object_pose_on_table(self.obj, self.scene, cx, cy, 0.0))
                self.placed = False
            self.body = add_visual_mesh(self.world, self.obj.mesh, self.T_initial, OBJECT_RGBA)
            self.home = self._home()
        except Exception:
            self.world.close()
            raise

    def __enter__(self) -> PlanRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.world.close()

    def _home(self) -> dict[str, float]:
        from pregrasp_cli.phases.poses import arm_ready

        self.world.set_joints(self.scene.robot.home if self.scene.robot.home is not None else arm_ready(self.world))
        return self.world.get_joints().as_map()

    # -- frames -----------------------------------------------------------------------------

    def keyframes(self) -> list[Frame]:
        """The plan's keyframes (see the module docstring); at least the start."""
        plan, src = self.plan, self.source
        frames = [Frame("start" if self.placed else "start (no pose yet)", self.T_initial, fit_hand=False)]
        best = _best_candidate(plan)
        if best is not None:
            k, cand = best
            where = f"adapt.candidates[{k}]"
            frames.append(Frame("contact", self.T_initial, _joints(cand["joints"], src, f"{where}.joints"),
                                contacts=_contacts(cand.get("contacts"), src, f"{where}.contacts")))
        slide = plan.get("slide")
        if isinstance(slide, dict):
            region = _region(slide, src)
            wps = slide.get("waypoints") or []
            T_end = _pose(slide["object_pose_final"], src, "slide.object_pose_final") \
                if slide.get("object_pose_final") else self.T_initial
            joints = _joints(wps[-1]["joints"], src, f"slide.waypoints[{len(wps) - 1}].joints") if wps else \
                (frames[-1].joints if len(frames) > 1 else None)
            frames.append(Frame("slide end", T_end, joints, region=region))
        grasp = plan.get("grasp")
        if isinstance(grasp, dict):
            T_obj = _pose(grasp["object_pose"], src, "grasp.object_pose") if grasp.get("object_pose") \
                else frames[-1].object_pose
            if not grasp.get("joints"):  # the grasp phase ran and found nothing
                return [*frames, Frame("no grasp found", T_obj, frames[-1].joints)]
            g = Frame("grasp", T_obj, self._complete(_joints(grasp["joints"], src, "grasp.joints"), grasp, src),
                      contacts=_contacts(grasp.get("contacts"), src, "grasp.contacts"))
            frames += [g] + [f for f in (self._lift(g, grasp),) if f is not None]
        return frames

    def _complete(self, joints: dict[str, float], grasp: dict, src: str) -> dict[str, float]:
        """Add arm joints from IK to ``hand_pose`` when a grasp lists hand joints only."""
        w = self.world
        if all(n in joints for n in w.arm_joint_names) or not grasp.get("hand_pose") or w.hand is None:
            return joints
        w.set_joints(self.home)
        w.set_joints({n: q for n, q in joints.items() if n in w.hand_joint_names})
        ik = w.arm_ik(w.hand.palm_link, _pose(grasp["hand_pose"], src, "grasp.hand_pose"), rng=0)
        return {**joints, **ik.joints.as_map()} if ik.success else joints

    def _lift(self, g: Frame, grasp: dict) -> Frame | None:
        w, src = self.world, self.source
        test = grasp.get("lift_test") or {}
        passed = bool(test.get("passed", False))
        segs = (self.plan.get("trajectory") or {}).get("segments") or []
        lifts = [s for s in segs if "lift" in str(s.get("name", "")) and s.get("waypoints")]
        if w.hand is None:
            return None
        w.set_joints(self.home)
        w.set_joints(g.joints)
        palm = w.hand.palm_link
        T_palm_grasp = w.link_pose(palm)
        if lifts:
            joints = _joints(lifts[-1]["waypoints"][-1], src, "trajectory.segments[lift].waypoints[-1]")
        elif test:
            T_target = T_palm_grasp.copy()
            T_target[2, 3] += float(test.get("lift_height", 0.10))
            seed = JointState.from_map({n: g.joints[n] for n in w.arm_joint_names if n in g.joints})
            ik = w.arm_ik(palm, T_target, seed=seed if seed.names else None, rng=0)
            if not ik.success:
                return None
            joints = {**g.joints, **ik.joints.as_map()}
        else:
            return None
        T_obj = g.object_pose
        if passed:
            w.set_joints(joints)
            T_obj = w.link_pose(palm) @ invert(T_palm_grasp) @ g.object_pose
        return Frame("lift" if passed else "lift (failed)", T_obj, joints)

    def timeline(self, max_frames: int = MAX_GIF_FRAMES) -> list[Frame]:
        """Keyframes with the slide (or trajectory) waypoints between them, at most ``max_frames``."""
        plan, src = self.plan, self.source
        keys = self.keyframes()
        steps: dict[str, list[Frame]] = {}  # in-between frames before the keyframe of that label
        slide = plan.get("slide") or {}
        region = _region(slide, src) if isinstance(slide, dict) and slide else None
        wps = slide.get("waypoints") or [] if isinstance(slide, dict) else []
        between = []
        for i, wp in enumerate(wps[:-1]):
            where = f"slide.waypoints[{i}]"
            T = _pose(wp["object_pose"], src, f"{where}.object_pose") if wp.get("object_pose") else self.T_initial
            between.append(Frame("slide", T, _joints(wp["joints"], src, f"{where}.joints"), region=region, key=False))
        steps["slide end"] = between
        labels = [f.label for f in keys]
        seen_slide = False
        for s in (plan.get("trajectory") or {}).get("segments") or []:  # arm motions between keyframes
            name = str(s.get("name", ""))
            seen_slide = seen_slide or "slide" in name
            if "slide" in name or "lift" in name:
                continue  # the slide's own waypoints carry object poses; the lift is a keyframe
            nxt = "contact" if "contact" in labels and not seen_slide else "grasp"
            if nxt not in labels:
                continue
            T = keys[labels.index(nxt) - 1].object_pose  # the object waits where the last keyframe left it
            steps.setdefault(nxt, []).extend(
                Frame(name, T, _joints(q, src, f"trajectory.segments[{name}].waypoints"), key=False)
                for q in s.get("waypoints") or [])
        groups = [steps.get(f.label, []) for f in keys]
        counts = _share(max(0, max_frames - len(keys)), [len(g) for g in groups])
        out: list[Frame] = []
        for f, mid, n in zip(keys, groups, counts):
            idx = np.linspace(0, len(mid) - 1, n).round().astype(int) if n else []
            out += [mid[i] for i in idx]
            out.append(f)
        return out

    # -- camera and drawing -----------------------------------------------------------------

    def camera(self, frames: Sequence[Frame], width: int, height: int) -> Camera:
        """One camera for ``frames``: the bounding sphere of object, F and hand, from a fixed direction."""
        from pregrasp_cli.sim.camera import hand_link_ids, look_at, robot_link_aabbs

        w = self.world
        corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
        lo, hi = self.obj.mesh.bounds
        box = lo + corners * (hi - lo)
        hand_links = hand_link_ids(w)
        pts = []
        for f in frames:
            pts.append(transform_points(f.object_pose, box))
            if f.region is not None:
                pts.append(np.c_[f.region, np.full(len(f.region), self.scene.table.height)])
            if f.fit_hand and f.joints is not None and hand_links:
                self._pose_robot(f)
                pts.append(robot_link_aabbs(w, hand_links).reshape(-1, 3))
        pts = np.concatenate([p.reshape(-1, 3) for p in pts])
        center = 0.5 * (pts.min(0) + pts.max(0))
        radius = max(MIN_RADIUS, float(np.max(np.linalg.norm(pts - center, axis=1))))
        return look_at(w, center, radius, width, height)

    def _pose_robot(self, f: Frame) -> None:
        self.world.set_joints(self.home, couple=False)
        if f.joints is not None:
            self.world.set_joints(f.joints)

    def draw(self, f: Frame, cam: Camera) -> Picture:
        """Render one frame with its overlays and label."""
        from pregrasp_cli.sim.camera import set_visual_pose

        self._pose_robot(f)
        set_visual_pose(self.world, self.body, f.object_pose)
        rgb, _, seg = self.world.render(cam.width, cam.height, cam.view, cam.proj)
        img = Image.fromarray(np.ascontiguousarray(rgb), "RGB").convert("RGBA")
        scale = max(1.0, cam.height / 240)
        if f.region is not None:
            img = self._draw_region(img, f.region, cam, np.asarray(seg), scale)
        d = ImageDraw.Draw(img)
        arrow = 0.25 * max(0.04, min(0.15, float(np.linalg.norm(self.obj.extents))))  # m
        for pos, nrm in f.contacts:
            n = nrm / max(np.linalg.norm(nrm), 1e-12)
            (p0, p1), front = cam.project([pos, pos + arrow * n])
            if not front.all():
                continue
            _arrow(d, p0, p1, NORMAL_RGB, max(1, round(scale)))
            r = 3 * scale
            d.ellipse([p0[0] - r, p0[1] - r, p0[0] + r, p0[1] + r], fill=CONTACT_RGB, outline=(0, 0, 0))
        _label(img, f.label, scale)
        return Picture(np.asarray(img.convert("RGB")), np.asarray(seg), self.body, f.label)

    def _draw_region(self, img: Image.Image, region: np.ndarray, cam: Camera, seg: np.ndarray,
                     scale: float) -> Image.Image:
        """F as a translucent polygon on the table top, hidden where anything stands in front of it."""
        z = self.scene.table.height + 1e-3
        px, front = cam.project(np.c_[region, np.full(len(region), z)])
        if not front.all():
            return img
        xy = [tuple(map(float, p)) for p in px]
        layer = Image.new("RGBA", img.size, (0, 0, 0, 0))
        d = ImageDraw.Draw(layer)
        d.polygon(xy, fill=REGION_FILL)
        d.line(xy + [xy[0]], fill=REGION_LINE, width=max(1, round(2 * scale)))
        visible = Image.fromarray(((seg == self.world.table) * 255).astype(np.uint8), "L")
        alpha = np.minimum(np.asarray(layer.getchannel("A")), np.asarray(visible))
        layer.putalpha(Image.fromarray(alpha.astype(np.uint8), "L"))
        return Image.alpha_composite(img, layer)


def _share(budget: int, sizes: list[int]) -> list[int]:
    """Split ``budget`` frames over groups of ``sizes`` in proportion (largest remainders), none over its size."""
    total = sum(sizes)
    if total <= budget:
        return list(sizes)
    exact = [budget * s / total for s in sizes]
    counts = [int(e) for e in exact]
    for i in sorted(range(len(sizes)), key=lambda i: (counts[i] - exact[i], i))[:budget - sum(counts)]:
        counts[i] += 1
    return counts


def _arrow(d: ImageDraw.ImageDraw, p0, p1, rgb, width: int) -> None:
    d.line([tuple(p0), tuple(p1)], fill=rgb, width=width)
    v = np.asarray(p1, float) - np.asarray(p0, float)
    length = float(np.linalg.norm(v))
    if length < 2:
        return
    u = v / length
    head = min(6.0 * width, 0.4 * length)
    side = np.array([-u[1], u[0]])
    for s in (1, -1):
        q = np.asarray(p1) - head * u + s * 0.5 * head * side
        d.line([tuple(p1), tuple(q)], fill=rgb, width=width)


def _font(scale: float) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=max(9, round(11 * scale)))
    except TypeError:  # Pillow built without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _label(img: Image.Image, text: str, scale: float, *, top: bool = True) -> None:
    """A dark band with white ``text`` along the top (or bottom) edge, drawn in place."""
    font = _font(scale)
    d = ImageDraw.Draw(img)
    x0, y0, x1, y1 = d.textbbox((0, 0), text, font=font)
    pad = round(3 * scale)
    h = (y1 - y0) + 2 * pad
    band = Image.new("RGBA", (img.width, h), (0, 0, 0, 150))
    y = 0 if top else img.height - h
    base = img if img.mode == "RGBA" else img.convert("RGBA")
    base.alpha_composite(band, (0, y))
    ImageDraw.Draw(base).text((pad, y + pad - y0), text, fill=(255, 255, 255), font=font)
    if base is not img:
        img.paste(base.convert(img.mode))


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------


def render_frames(plan: dict[str, Any], size: tuple[int, int] = DEFAULT_SIZE, *, source: str = "plan",
                  animation: bool = False, max_frames: int = MAX_GIF_FRAMES) -> list[Picture]:
    """Rendered keyframes (or, with ``animation``, the whole subsampled timeline) of ``plan``."""
    width, height = size
    with PlanRenderer(plan, source) as r:
        keys = r.keyframes()
        cam = r.camera(keys, width, height)
        frames = r.timeline(max_frames) if animation else keys
        return [r.draw(f, cam) for f in frames]


def keyframe_strip(pictures: Sequence[Picture]) -> Image.Image:
    """Frames side by side: (n * w) x h."""
    w, h = pictures[0].rgb.shape[1], pictures[0].rgb.shape[0]
    strip = Image.new("RGB", (w * len(pictures), h), (255, 255, 255))
    for i, pic in enumerate(pictures):
        strip.paste(pic.image(), (i * w, 0))
    return strip


def _png_bytes(img: Image.Image) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=False, compress_level=6)  # no text chunks, no time chunk
    return buf.getvalue()


def _gif_bytes(pictures: Sequence[Picture], keys: Sequence[bool]) -> bytes:
    frames = [p.image().quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
              for p in pictures]
    durations = [KEY_MS if k else STEP_MS for k in keys]
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0,
                   optimize=False, disposal=1)
    return buf.getvalue()


def _write(path: str | Path, data: bytes) -> Path:
    """Write ``data`` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def render_plan_png(plan: dict[str, Any], path: str | Path, size: tuple[int, int] = DEFAULT_SIZE, *,
                    source: str = "plan") -> Path:
    """Write the keyframe strip of ``plan`` to ``path`` (PNG, (n * w) x h); returns the path."""
    return _write(path, _png_bytes(keyframe_strip(render_frames(plan, size, source=source))))


def render_plan_gif(plan: dict[str, Any], path: str | Path, size: tuple[int, int] = DEFAULT_SIZE, *,
                    source: str = "plan", max_frames: int = MAX_GIF_FRAMES) -> Path:
    """Write an animated GIF (w x h, at most ``max_frames`` frames, looping) of ``plan``."""
    width, height = size
    with PlanRenderer(plan, source) as r:
        keys = r.keyframes()
        cam = r.camera(keys, width, height)
        frames = r.timeline(max_frames)
        pics = [r.draw(f, cam) for f in frames]
    return _write(path, _gif_bytes(pics, [f.key for f in frames]))


def render_plan(plan: dict[str, Any], path: str | Path, size: tuple[int, int] = DEFAULT_SIZE, *,
                source: str = "plan") -> Path:
    """PNG strip or GIF animation, chosen by the suffix of ``path`` (``.png`` / ``.gif``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return render_plan_gif(plan, path, size, source=source)
    if suffix == ".png":
        return render_plan_png(plan, path, size, source=source)
    raise InputError(f"unknown picture type {suffix or '(none)'!r}: use .png or .gif", file=str(path), field="--output")


@dataclass(frozen=True)
class SheetEntry:
    """One tile of a contact sheet: the plan's file, object name, success and why it failed (if it did)."""

    path: str
    name: str
    success: bool
    error: str | None = None


def render_contact_sheet(paths: Iterable[str | Path], out: str | Path, size: tuple[int, int] = DEFAULT_SIZE,
                         *, columns: int | None = None) -> list[SheetEntry]:
    """One tile per plan (its last keyframe), green/red border for success/failure, object name.

    A plan that cannot be rendered gets a grey tile naming the error. Returns the entries in order.
    """
    from pregrasp_cli.planio import read_plan

    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("no pregrasp plan files (*.json) to render", field="PLAN")
    tw, th = size
    cols = columns or math.ceil(math.sqrt(len(paths)))
    rows = math.ceil(len(paths) / cols)
    sheet = Image.new("RGB", (cols * tw, rows * th), (255, 255, 255))
    entries = []
    for i, path in enumerate(paths):
        tile, entry = _tile(path, tw, th, read_plan)
        sheet.paste(tile, ((i % cols) * tw, (i // cols) * th))
        entries.append(entry)
    _write(out, _png_bytes(sheet))
    return entries


def _tile(path: Path, tw: int, th: int, read_plan) -> tuple[Image.Image, SheetEntry]:
    inner = (max(16, tw - 2 * BORDER), max(16, th - 2 * BORDER))
    try:
        plan = read_plan(path)
        name = str((plan.get("object") or {}).get("name") or path.stem)
        success = bool((plan.get("result") or {}).get("success", False))
        pic = render_frames(plan, inner, source=str(path))[-1]
        img, error = pic.image(), None
    except PregraspError as exc:
        name, success, error = path.stem, False, str(exc)
        img = Image.new("RGB", inner, (120, 120, 120))
        _label(img, error[:60], 1.0, top=False)
    tile = Image.new("RGB", (tw, th), SUCCESS_RGB if success else FAILURE_RGB)
    tile.paste(img, (BORDER, BORDER))
    phase = plan.get("phase", "?") if error is None else "error"
    _label(tile, f"{name}  {'OK' if success else 'FAIL'} ({phase})", max(1.0, th / 240), top=False)
    return tile, SheetEntry(str(path), name, success, error)
