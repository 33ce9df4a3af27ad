"""Run the authors' LTD GCN and HisRepItself AttModel beside posecast's with the same state_dict.

    python benchmarks/gcn_reference_check.py LTD_CHECKOUT HISREP_CHECKOUT

LTD_CHECKOUT holds wei-mao-2019/LearnTrajDep's ``utils/model.py`` (with an ``utils/__init__.py``),
HISREP_CHECKOUT wei-mao-2019/HisRepItself's ``model/{GCN,AttModel,__init__}.py`` and ``utils/util.py``;
nothing of them is part of posecast. Random weights (BatchNorm statistics moved by three training
passes), eval mode, random mm inputs prepared as the authors' data loaders do; prints the largest
difference of the predictions (benchmarks/RESULTS.md).
"""

import importlib
import sys

import numpy as np
import torch

from posecast.models import build_model, model_config
from posecast.models.dct import dct_matrix

torch.Tensor.cuda = lambda self, *a, **k: self  # the authors move every tensor to the GPU by hand
torch.manual_seed(0)
# --- LTD ---
LTD, HISREP = sys.argv[1], sys.argv[2]
sys.path.insert(0, LTD)
ltd_model = importlib.import_module("utils.model")

sys.path.pop(0)
del sys.modules["utils"]
theirs = ltd_model.GCN(input_feature=35, hidden_feature=256, p_dropout=0.5, num_stage=12, node_n=66)
ours = build_model(model_config(backbone="ltd", head="linear"), skeleton="h36m", rep="xyz")
theirs.train()
x = torch.randn(8, 35, 66) * 300  # mm
for _ in range(3):  # move the BatchNorm running statistics away from their start
    theirs(torch.randn(8, 66, 35) * 300)
ours.load_state_dict({"gcn." + k: v for k, v in theirs.state_dict().items()})
theirs.eval()
ours.eval()
xd = x.double().numpy()

D = dct_matrix(35).numpy()
i_idx = np.append(np.arange(10), np.repeat([9], 25))
inp = np.matmul(D[:35], xd[:, i_idx]).transpose(0, 2, 1)  # (B, 66, 35), as h36motion3d.py
out = theirs(torch.from_numpy(inp).float())
idct = torch.from_numpy(np.linalg.inv(D)).float()
frames = torch.matmul(idct[:, :35], out.transpose(1, 2))  # (B, 35, 66) as main_3d.test
mine = ours.predict(x[:, :10].float() / 1000, 25) * 1000
err = (mine - frames[:, 10:]).abs().max().item()
print(f"LTD: max |ours - authors'| over 25 predicted frames = {err:.2e} mm (values ~{frames.abs().mean():.0f} mm)")
assert err < 1e-2

# --- HisRepItself ---
sys.path.insert(0, HISREP)
AttModel = importlib.import_module("model.AttModel")

theirs = AttModel.AttModel(in_features=66, kernel_size=10, d_model=256, num_stage=12, dct_n=20)
ours = build_model(model_config(backbone="hisrep", head="linear"), skeleton="h36m", rep="xyz")
theirs.train()
for _ in range(3):
    theirs(torch.randn(8, 60, 66) * 300, input_n=50, output_n=10, itera=1)
ours.load_state_dict(theirs.state_dict())
theirs.eval()
ours.eval()
src = torch.cumsum(torch.randn(8, 60, 66) * 10, dim=1) + torch.randn(1, 1, 66) * 300  # smooth-ish mm
with torch.no_grad():
    a = theirs(src, input_n=50, output_n=10, itera=3)
    a = a[:, 10:].transpose(1, 2).reshape(8, 30, -1)[:, :25]
    b = ours.predict(src[:, :50] / 1000, 25) * 1000
    err = (a - b).abs().max().item()
    print(
        f"HisRep: max |ours - authors'| over 25 frames (3 roll-outs) = {err:.2e} mm (values ~{a.abs().mean():.0f} mm)"
    )
    a1 = theirs(src, input_n=50, output_n=10, itera=1)[:, :, 0]
    b1 = ours(src[:, :50] / 1000, src[:, 50:] / 1000).pred * 1000  # metres → mm
    print(f"HisRep training pass (20 frames): max diff {(a1 - b1).abs().max().item():.2e} mm")
    assert err < 1e-2
