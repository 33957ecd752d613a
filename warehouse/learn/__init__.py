"""Learners: IAC, SNAC, SEAC and their hierarchical versions HIAC, HSNAC, HSEAC.

``warehouse.learn.trainer.train(config, out_dir)`` trains and writes a run folder
(docs/CONTRACTS.md); ``warehouse.learn.policy.load_policy(path)`` turns a
checkpoint into a Policy that acts like a heuristic. This package is the only
place that imports torch; importing ``warehouse.learn`` itself does not.
"""


def is_checkpoint_path(value: object) -> bool:
    """True when a ``--policy`` argument names a trained checkpoint (a ``.pt`` file), not a heuristic.

    Lives here, not in ``policy.py``, so that callers can test it without importing torch.
    """
    return str(value).endswith(".pt")
