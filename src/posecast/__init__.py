"""posecast: 3D human motion prediction with Structured Prediction Layers (Aksan et al., ICCV 2019).

The front door: a few functions that cover a first day's work, loaded on first use (``import posecast``
starts no torch; each function imports what it needs)::

    import posecast

    posecast.list_models(), posecast.list_protocols(), posecast.list_datasets(), posecast.list_presets()
    posecast.prepare("amass", raw="raw/amass", out="stores/amass")           # a raw folder → a store
    fit = posecast.train("amass/rnn-spl", data="stores/amass", out="runs/a")  # a preset → a run folder
    forecaster = posecast.load("runs/a")                                      # the run's best weights
    result = posecast.evaluate(forecaster, protocol="amass-spl", data="stores/amass")
    posecast.score(pred, target, protocol="amass-spl")                       # predictions of any codebase
    model = posecast.create_model("rnn", skeleton="smpl", rep="rotmat")       # an untrained torch module

Every function lives in :mod:`posecast.api`, beside the ones the command line runs.
"""

from posecast.lazy import lazy_exports

__version__ = "0.1.0"

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.api": (
            "list_models",
            "list_protocols",
            "list_datasets",
            "list_presets",
            "create_model",
            "load",
            "evaluate",
            "score",
            "train",
            "prepare",
        ),
    },
)
