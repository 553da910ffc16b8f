"""The motions of one set: ground truth, its noisy copy, each method's output, and the broken attention check.

All variants of a set share the ground truth's grounding offset (its lowest sole at y = 0), so a noisy leg that
dips through the floor is seen doing so.
"""

from __future__ import annotations

import numpy as np

from processing.motion import Motion
from processing.stimuli.config import SetPlan, VariantPlan

__all__ = ["ground_truth", "noisy", "variant_motion", "broken"]


def ground_truth(plan: SetPlan, clip: Motion) -> Motion:
    """The set's frames of ``clip``, grounded: a slice, or a looping clip tiled to ``plan.n_frames`` frames.

    A non-looping clip is never tiled (the config loader refuses a duration longer than the clip); in the viewer
    it loops by jumping back from its last frame to its first, as every variant of the set does at the same time.
    """
    kind, a, b = plan.cut
    cut = clip.slice(a, b) if kind == "slice" else clip.tile(a / clip.fps)
    if cut.n_frames != plan.n_frames:
        raise ValueError(f"set {plan.set_id}: expected {plan.n_frames} frames, the clip gave {cut.n_frames}")
    return cut.grounded()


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

    return smooth(noisy_motion, variant.method, **variant.params)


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
