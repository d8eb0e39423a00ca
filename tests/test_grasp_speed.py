"""Work the grasp phase saves without changing its results: lifts repeated bit for bit are not re-run."""

from __future__ import annotations

from types import SimpleNamespace

from pregrasp_cli.model import JointState


def _sampler(configs):
    """Samples 0..len(configs)-1, all stable and good; sample i ends at joint value configs[i]."""
    class Sampler:
        def specs(self, grasp, level):
            return list(range(len(configs)))

        def adapt(self, grasp, level, index, spec):
            q = SimpleNamespace(force_closure=True, epsilon_l1=0.5)
            return SimpleNamespace(stable=True, epsilon=0.5, reason="x", quality=q, contacts=[],
                                   joints=JointState(("j",), (configs[index],)))
    return Sampler()


def test_a_sample_ending_at_joints_lift_tested_before_reuses_that_lift(monkeypatch):
    from pregrasp_cli.phases import grasp as G

    simulated = []

    def lift(w, obj, pose, grasp, joints, **k):
        simulated.append((grasp.name, joints.positions[0]))
        return SimpleNamespace(passed=False, reason=f"object moved {joints.positions[0]:.3f} m in the hand (> x)",
                               object_displacement=joints.positions[0])

    monkeypatch.setattr(G, "lift_test", lift)
    world = SimpleNamespace(restore=lambda _id: None, snapshot=lambda: 0, scratch=lambda: None)
    lifts, reasons = {}, {}
    entry = {"seconds": 0.0, "samples": 0, "stable": 0, "lifts": 0}
    out = G._plan_level(world, _sampler([0.1, 0.2, 0.1, 0.3, 0.2]), [0, 1], SimpleNamespace(obj=None), None,
                        SimpleNamespace(name="g"), 0, entry, reasons, seed=0, mu=0.5, finger_torques=(0.8,),
                        time_cap=None, lifts=lifts)
    assert out is None
    assert simulated == [("g", 0.1), ("g", 0.2), ("g", 0.3)]  # 0.1 and 0.2 again: from the cache
    assert entry["lifts"] == 5  # every lift-tested sample still counts
    assert reasons["lift failed (object moved 0.100 m in the hand)"] == 2
    assert reasons["lift failed (object moved 0.200 m in the hand)"] == 2
    # another grasp type at the same joints squeezes differently: simulated anew
    G._plan_level(world, _sampler([0.1]), [0, 1], SimpleNamespace(obj=None), None, SimpleNamespace(name="h"), 0,
                  dict(entry), {}, seed=0, mu=0.5, finger_torques=(0.8,), time_cap=None, lifts=lifts)
    assert simulated[-1] == ("h", 0.1) and len(lifts) == 4


def test_a_sample_whose_lift_fails_is_lift_tested_at_the_next_grip_strength(monkeypatch):
    """Each lifted sample tries the grip strengths in order until one holds; that lift is the winner's."""
    from pregrasp_cli.phases import grasp as G
    from pregrasp_cli.phases.grasp_lift import FINGER_TORQUE, GRIP_TORQUES

    assert GRIP_TORQUES[0] == FINGER_TORQUE and len(GRIP_TORQUES) >= 2
    simulated = []

    def lift(w, obj, pose, grasp, joints, *, finger_torque, seed, kinematics):
        simulated.append((joints.positions[0], finger_torque))
        held = (joints.positions[0], finger_torque) == (0.2, 0.5)
        return SimpleNamespace(passed=held, reason="held" if held else "object moved 0.015 m in the hand (> x)",
                               finger_torque=finger_torque, object_displacement=0.001 if held else 0.015)

    monkeypatch.setattr(G, "lift_test", lift)
    monkeypatch.setattr(G, "evaluate_grasp", lambda *a, **k: "full quality")
    world = SimpleNamespace(restore=lambda _id: None, snapshot=lambda: 0, scratch=lambda: None)
    entry = {"seconds": 0.0, "samples": 0, "stable": 0, "lifts": 0}
    sampler = _sampler([0.1, 0.2, 0.3])
    sampler.center = sampler.vertices_world = None
    out = G._plan_level(world, sampler, [0, 1], SimpleNamespace(obj=None), None,
                        SimpleNamespace(name="g"), 0, entry, {}, seed=0, mu=0.5, finger_torques=(0.8, 0.5),
                        time_cap=None, lifts={})
    sample, result = out
    assert simulated == [(0.1, 0.8), (0.1, 0.5), (0.2, 0.8), (0.2, 0.5)]  # 0.3 never needed
    assert sample.joints.positions == (0.2,) and result.finger_torque == 0.5 and entry["lifts"] == 4
    simulated.clear()
    out = G._plan_level(world, _sampler([0.1, 0.2]), [0, 1], SimpleNamespace(obj=None), None,
                        SimpleNamespace(name="g"), 0, dict(entry), {}, seed=0, mu=0.5, finger_torques=(0.8,),
                        time_cap=None, lifts={})
    assert out is None and simulated == [(0.1, 0.8), (0.2, 0.8)]  # one strength: one lift per sample


def test_a_softer_grip_is_tried_only_after_a_lift_that_carried_the_object_for_a_while():
    from pregrasp_cli.phases.grasp_lift import LEFT_BEHIND, LiftResult, softer_grip_may_hold

    def result(passed, disp, rot=0.0):
        return LiftResult(passed, disp, rot, 0.0, 0.1, 0.8, "held" if passed else "slipped")

    assert softer_grip_may_hold(result(False, 0.012))  # slipped in the hand
    assert softer_grip_may_hold(result(False, 0.006, 0.4))  # turned in the hand
    assert not softer_grip_may_hold(result(False, LEFT_BEHIND))  # stayed on the table as the hand rose
    assert not softer_grip_may_hold(result(False, float("nan")))  # the lifted pose was unreachable
    assert not softer_grip_may_hold(result(True, 0.004))


def test_light_objects_get_a_third_gentler_grip():
    """grip_torques: every object the GRIP_TORQUES, softer and softer; one of at most LIGHT_OBJECT_MASS
    then LIGHT_GRIP, softer still. plan_types uses them by default."""
    import inspect

    from pregrasp_cli.phases import grasp as G
    from pregrasp_cli.phases.grasp_lift import GRIP_TORQUES, LIGHT_GRIP, LIGHT_OBJECT_MASS, grip_torques

    assert list(GRIP_TORQUES) == sorted(set(GRIP_TORQUES), reverse=True) and LIGHT_GRIP < GRIP_TORQUES[-1]
    assert grip_torques(1.5) == grip_torques(LIGHT_OBJECT_MASS + 1e-6) == GRIP_TORQUES
    assert grip_torques(0.02) == grip_torques(LIGHT_OBJECT_MASS) == (*GRIP_TORQUES, LIGHT_GRIP)
    for fn in (G.plan_types, G.grasp_phase, G.direct_grasp):
        assert inspect.signature(fn).parameters["finger_torques"].default is None
