"""The motions of one set: ground truth, its noisy copy, each method's output, and the broken attention check.

All variants of a set share the ground truth's grounding offset (its lowest sole at y = 0), so a noisy leg that
dips through the floor is seen doing so.
"""

from __future__ import annotations

import numpy as np

from processing.motion import Motion
from processing.stimuli.character import CharacterMesh
from processing.stimuli.plan import SetPlan, VariantPlan

__all__ = ["broken", "from_file", "ground_truth", "lowest_point", "noisy", "real_noisy", "set_frames", "trial",
           "variant_motion"]


def ground_truth(plan: SetPlan, clip: Motion, mesh: CharacterMesh) -> Motion:
    """The set's frames of ``clip``, standing on the floor: the lowest sole of ``mesh`` over the clip at y = 0.

    The frames are a slice, or a looping clip tiled to ``plan.n_frames`` frames. A non-looping clip is never
    tiled (the config loader refuses a duration longer than the clip); in the viewer it loops by jumping back
    from its last frame to its first, as every variant of the set does at the same time.
    """
    cut = set_frames(plan, clip)
    return _lifted(cut, lowest_point(cut, mesh))


def set_frames(plan: SetPlan, clip: Motion) -> Motion:
    """The set's frames of ``clip`` as they are (not grounded): a slice, or a looping clip tiled."""
    from processing.stimuli.sources import cut_motion

    cut = cut_motion(plan.cut, clip)
    if cut.n_frames != plan.n_frames:
        raise ValueError(f"set {plan.set_id}: expected {plan.n_frames} frames, the clip gave {cut.n_frames}")
    return cut


def _lifted(motion: Motion, lowest: float) -> Motion:
    translation = motion.translation.copy()
    translation[:, 1] -= lowest
    return motion.replace(translation=translation)


def real_noisy(plan: SetPlan, clip: Motion, mesh: CharacterMesh) -> Motion:
    """A set's real noisy input on its frames, lifted as the ground truth is (or, without one, onto the floor).

    With a clip, ``plan.noisy["source"]`` is aligned to the clip (offset, fps by slerp); without, ``clip`` is
    the noisy file itself.
    """
    from processing.datasets import load
    from processing.stimuli.sources import align_noisy, cut_frames

    cut = set_frames(plan, clip)
    lowest = lowest_point(cut, mesh)
    if not plan.has_truth:
        return _lifted(cut, lowest)
    info = plan.noisy or {}
    start, stop = cut_frames(plan.cut, clip.n_frames) or (0, 0)
    aligned, _ = align_noisy(info["file"], load(info["source"]), plan.clip or "", clip, info["offset"], start, stop)
    return _lifted(aligned.replace(source=cut.source, clip=cut.clip), lowest)


def from_file(variant: VariantPlan, plan: SetPlan, clip: Motion, mesh: CharacterMesh) -> Motion:
    """A method's output read from ``variant.source``: its frames ``params["frames"]``, lifted as the truth is."""
    from processing.datasets import load

    start, stop = variant.params["frames"]
    if variant.source is None:
        raise ValueError(f"variant {variant.name!r} has no source file")
    return _lifted(load(variant.source).slice(start, stop), lowest_point(set_frames(plan, clip), mesh))


def lowest_point(motion: Motion, mesh: CharacterMesh) -> float:
    """The lowest height that a foot vertex of ``mesh`` reaches while it plays ``motion``, metres.

    Feet, not the whole body: a cartwheel's hands may dip a little below the floor, but feet that float above
    it through a whole walk would be seen at once.

    Skinning is rigid (one joint per vertex), so a vertex's height at frame t is
    ``R[t, j][1] . (v - rest[j]) + p[t, j][1]`` with ``R`` the joint's world rotation: one einsum over (T, V).
    """
    from processing import rotations as rot
    from processing.stimuli.character import rest_positions

    skeleton = motion.skeleton
    world = np.empty_like(motion.rotations)
    world[:, 0] = motion.rotations[:, 0]
    for d in range(1, int(skeleton.depth.max()) + 1):  # loop over tree depth only
        js = np.flatnonzero(skeleton.depth == d)
        world[:, js] = rot.quat_multiply(world[:, skeleton.parents[js]], motion.rotations[:, js])
    up_row = rot.quat_to_matrix(world)[:, :, 1, :]  # (T, J, 3)
    on_floor = mesh.feet if mesh.feet.any() else np.ones(len(mesh.joints), bool)
    joints = mesh.joints[on_floor].astype(np.intp)
    local = mesh.positions[on_floor].astype(np.float64) - rest_positions(skeleton)[joints]  # (V, 3)
    heights = np.einsum("tvc,vc->tv", up_row[:, joints], local) + motion.positions()[:, joints, 1]
    return float(heights.min())


def noisy(plan: SetPlan, truth: Motion) -> Motion:
    """The noise model of the set applied to the (grounded) ground truth."""
    from processing import noise

    return noise.apply(truth, plan.noise_model, seed=plan.noise_seed, **plan.noise_params)


def variant_motion(variant: VariantPlan, truth: Motion, noisy_motion: Motion) -> Motion:
    """The motion shown for ``variant``: every method starts from the same noisy motion."""
    if variant.kind == "ground_truth":
        return truth
    if variant.kind == "noisy":
        return noisy_motion
    if variant.kind == "broken":
        return broken(truth, **variant.params)
    from processing import smooth

    try:
        return smooth(noisy_motion, variant.method, **variant.params)
    except Exception as exc:  # a plugin's own failure: one line naming the variant, not a traceback mid-build
        problem = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        raise ValueError(f"variant {variant.name!r} (method {variant.method!r}) fails on this set's clip: "
                         f"{problem}") from None


def trial(plan: SetPlan, clip: Motion) -> list[tuple[int, str]]:
    """Each method variant run on the set's noisy frames as the build will run it (not grounded, which moves
    every variant alike): ``(index, problem)`` of those that fail, for ``jitterlab build --check``.

    A set with real noisy input is tried on its clip's frames with the set's noise model instead.
    """
    truth = set_frames(plan, clip)
    noisy_motion = noisy(plan, truth)
    failed = []
    for i, v in enumerate(plan.variants):  # a handful of variants, each vectorised
        if v.kind != "method":
            continue
        try:
            variant_motion(v, truth, noisy_motion)
        except ValueError as exc:
            failed.append((i, str(exc)))
    return failed


def broken(truth: Motion, sd_deg: float, seed: int) -> Motion:
    """``truth`` with every moving joint shaken by an independent random rotation each frame.

    Parameters
    ----------
    truth : Motion, T frames, J joints
    sd_deg : float
        Standard deviation of each rotation-vector component, degrees; 25 makes a violent tremor that no
        attentive participant ranks above a real variant.
    seed : int
        Seed of ``numpy.random.Generator(PCG64(seed))``.
    """
    from processing import rotations as rot

    if not sd_deg > 0:
        raise ValueError(f"sd_deg must be > 0, got {sd_deg}")
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    moving = ~np.array(truth.skeleton.fixed)
    shake = rng.normal(0.0, np.radians(sd_deg), size=(truth.n_frames, truth.n_joints, 3))
    shake[:, ~moving] = 0.0
    shaken = rot.quat_multiply(truth.rotations, rot.rotvec_to_quat(shake))
    return truth.replace(rotations=rot.unroll(rot.normalise(shaken), axis=0))
