"""Rigid-body algorithms from Python: equal to the Rust results to the bit
(`crocus inspect --json`), and to Pinocchio 4.0.0 to 1e-9 (the committed
fixtures of tools/gen_pinocchio_fixture.py)."""

import json
import subprocess
import warnings

import numpy as np
import pytest

import crocus

FIXTURES = ["solo12", "branched", "arm7", "jointzoo", "testbot", "jointzoo_armature"]


def load_fixture(root, name):
    with open(root / f"tests/fixtures/pinocchio_{name}.json") as f:
        return json.load(f)


def rel_close(a, b, tol=1e-9):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    scale = max(1.0, np.abs(b).max(initial=0.0))
    assert np.abs(a - b).max(initial=0.0) <= tol * scale


@pytest.mark.parametrize("name", ["solo12", "branched", "arm7", "jointzoo", "testbot"])
def test_equals_pinocchio(root, name):
    fx = load_fixture(root, name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = crocus.Model.from_urdf(root / fx["urdf"], free_flyer=fx["free_flyer"])
    assert (m.nq, m.nv) == (fx["nq"], fx["nv"])
    for p in fx["points"][:5]:
        q, v, a, tau = p["q"], p["v"], p["a"], p["tau"]
        rel_close(m.rnea(q, v, a), p["rnea"])
        rel_close(m.nle(q, v), p["nle"])
        rel_close(m.crba(q), p["crba"])
        rel_close(m.aba(q, v, tau), p["aba"])
        rel_close(m.com(q), p["com"])
        dq, dv, M = m.rnea_derivatives(q, v, a)
        rel_close(dq, p["dtau_dq"])
        rel_close(dv, p["dtau_dv"])
        rel_close(M, p["crba"])
        ddq, ddv, Minv = m.aba_derivatives(q, v, tau)
        rel_close(ddq, p["ddq_dq"])
        rel_close(ddv, p["ddq_dv"])
        rel_close(Minv, p["Minv"])
        for f, o in enumerate(p["oMf"]):
            H = m.frame_placement(q, f)
            rel_close(H[:3, :3], o["R"])
            rel_close(H[:3, 3], o["p"])
        for fname, fr in p["frames"].items():
            for ref in ["LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED"]:
                rel_close(m.frame_jacobian(q, fname, ref.lower()), fr[f"J_{ref}"])


def test_equals_the_rust_results_to_the_bit(root, crocus_bin):
    fx = load_fixture(root, "solo12")
    m = crocus.Model.from_urdf(root / fx["urdf"], free_flyer=True)
    for p in fx["points"][:3]:
        args = [crocus_bin, "inspect", str(root / fx["urdf"]), "--free-flyer", "--json", "--frames", "FL_FOOT,HR_FOOT"]
        for k in ["q", "v", "a", "tau"]:
            args += [f"--{k}", ",".join(repr(float(x)) for x in p[k])]
        ref = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
        q, v, a, tau = p["q"], p["v"], p["a"], p["tau"]
        assert m.rnea(q, v, a).tolist() == ref["rnea"]
        assert m.nle(q, v).tolist() == ref["nle"]
        assert m.crba(q).tolist() == ref["M"]
        assert m.aba(q, v, tau).tolist() == ref["aba"]
        assert m.com(q).tolist() == ref["com"]
        dq, dv, _ = m.rnea_derivatives(q, v, a)
        assert dq.tolist() == ref["drnea_dq"] and dv.tolist() == ref["drnea_dv"]
        ddq, ddv, _ = m.aba_derivatives(q, v, tau)
        assert ddq.tolist() == ref["daba_dq"] and ddv.tolist() == ref["daba_dv"]
        for f in ["FL_FOOT", "HR_FOOT"]:
            assert m.frame_placement(q, f).tolist() == ref["frames"][f]["placement"]
            assert m.frame_jacobian(q, f, "local_world_aligned").tolist() == ref["frames"][f]["jacobian"]


def test_names_and_neutral(root):
    m = crocus.Model.from_urdf(root / "problems/robots/solo12.urdf", free_flyer=True)
    assert m.joint_names[:2] == ["universe", "root_joint"]
    assert m.frame_id("FL_FOOT") == m.frame_names.index("FL_FOOT")
    q = m.neutral()
    assert q.shape == (19,) and q[6] == 1.0
    assert m.crba(q).shape == (18, 18)


def test_bad_inputs_raise_clear_errors(root, tmp_path):
    m = crocus.Model.from_urdf(root / "problems/robots/solo12.urdf", free_flyer=True)
    q, v = m.neutral(), np.zeros(18)
    with pytest.raises(ValueError, match="q: expected 19 numbers, got 18"):
        m.rnea(v, v, v)
    with pytest.raises(ValueError, match=r"v\[2\] is NaN"):
        m.nle(q, [0, 0, float("nan")] + [0] * 15)
    with pytest.raises(ValueError, match="expected a 1-D array"):
        m.crba("not a vector")
    with pytest.raises(ValueError, match="unknown frame `FL_FOT`; did you mean `FL_FOOT`"):
        m.frame_placement(q, "FL_FOT")
    with pytest.raises(ValueError, match=r"unknown frame `nothing_like_it` \(35 frames"):
        m.frame_placement(q, "nothing_like_it")
    with pytest.raises(ValueError, match="frame 999"):
        m.frame_jacobian(q, 999)
    with pytest.raises(ValueError, match="reference `global`"):
        m.frame_jacobian(q, "FL_FOOT", "global")
    with pytest.raises(FileNotFoundError):
        crocus.Model.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    with pytest.raises(crocus.UrdfError, match="bad.urdf"):
        crocus.Model.from_urdf(bad)


def test_odd_urdfs_warn_with_the_line(root):
    odd = sorted((root / "tests/fixtures/odd_urdf").glob("*.urdf"))
    assert odd
    with pytest.warns(UserWarning, match=r"\.urdf:\d+:\d+"):
        for f in odd:
            crocus.Model.from_urdf(f)
