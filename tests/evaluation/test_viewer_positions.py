"""``posecast view`` draws a positions prediction as the 3D protocols score it — completed
from the truth with the twin joints copied (``metrics.complete_positions``)."""

from __future__ import annotations

import numpy as np
import pytest

from posecast.evaluation.protocols import get_protocol, list_protocols
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.viewer import forecasters_view_set

_POSITION_PROTOCOLS = [name for name in list_protocols() if get_protocol(name).metric == "mpjpe"]


@pytest.mark.parametrize("name", _POSITION_PROTOCOLS)
def test_the_view_draws_what_mpjpe_scores(name, request):
    proto = get_protocol(name)
    stores = {
        "h36m": "small_h36m_store",
        "cmu": "small_cmu_store",
        "amass-3d": "small_amass3d_store",
        "3dpw": "small_3dpw_store",
    }
    if proto.dataset not in stores:
        pytest.skip(f"no small {proto.dataset} store here")
    samples = protocol_samples(request.getfixturevalue(stores[proto.dataset]), proto)
    skel = samples.scoring_skeleton()
    forecaster = baseline_forecaster("constant-velocity", skeleton=skel, protocol=proto)
    view = forecasters_view_set({"cv": forecaster}, samples, windows=len(samples.seed))  # every window
    pred = np.stack([w.predictions["cv"] for w in view.windows])  # (N, T, J, 3) mm
    truth = np.stack([w.truth for w in view.windows])
    for dst, src in skel.coinciding:
        np.testing.assert_array_equal(pred[..., dst, :], pred[..., src, :])  # the twins copied, as scoring does
    joints = list(skel.position_joints) if proto.mpjpe_joints == "predicted" else slice(None)  # amass-3d: 18 of 22
    per_frame = np.linalg.norm(pred - truth, axis=-1)[..., joints].mean(-1).mean(0)  # over the joints, then windows
    expected = evaluate_samples(forecaster, samples)["per_frame"]["mpjpe"]
    np.testing.assert_allclose(per_frame, expected, rtol=1e-9, atol=1e-9)
