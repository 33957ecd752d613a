"""The C++ kernel reproduces the Python reference dynamics step for step."""

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.gtp import fast
from warehouse.envs.gtp.env import GtpEnv
from warehouse.heuristics import make_policy

pytestmark = pytest.mark.skipif(not fast.available(), reason="warehouse._core without GtpKernel")


@pytest.mark.parametrize("layout,policy,steps,kw", [
    ("gtp/small", "random", 500, {}),
    ("gtp/small", "cta", 500, {}),
    ("gtp/large", "cta", 200, {"observation": "global"}),
    ("tests/data/layouts/valid/gtp_tiny.json", "random", 300, {"enforce_mask": False, "path_search": "optimal"}),
])
def test_cpp_matches_python(layout, policy, steps, kw):
    L = load_layout(layout)
    envs = [GtpEnv(L, backend=b, max_steps=steps, **kw) for b in ("python", "cpp")]
    pols = [make_policy(policy) for _ in envs]
    batches = [e.reset(seed=7) for e in envs]
    for e, p in zip(envs, pols):
        p.reset(e, seed=7)
    for t in range(steps + 1):
        a, b = batches
        for k in ("agv", "picker"):
            np.testing.assert_array_equal(a.obs[k], b.obs[k], err_msg=f"obs {k} step {t}")
            np.testing.assert_array_equal(a.mask[k], b.mask[k], err_msg=f"mask {k} step {t}")
            np.testing.assert_allclose(a.reward[k], b.reward[k], rtol=0, atol=1e-7, err_msg=f"reward step {t}")
            np.testing.assert_array_equal(a.deciding[k], b.deciding[k])
        assert {k: v for k, v in a.info.items()} == {k: v for k, v in b.info.items()}, t
        np.testing.assert_array_equal(envs[0].state(), envs[1].state())
        if a.done:
            break
        acts = [p.act(x.obs, x.mask) for p, x in zip(pols, batches)]
        for k in acts[0]:
            np.testing.assert_array_equal(acts[0][k], acts[1][k])
        batches = [e.step(x) for e, x in zip(envs, acts)]
    assert batches[0].done
