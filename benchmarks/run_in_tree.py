"""Run a script with the warehouse package of another checkout, to benchmark an older commit beside this one.

    git worktree add --detach /tmp/old COMMIT
    cp <site-packages>/warehouse/_core*.so /tmp/old/warehouse/     # the built C++ core (unchanged between the two)
    python benchmarks/run_in_tree.py /tmp/old /tmp/old/benchmarks/bench_train.py --algos hseac ...

An editable install redirects ``import warehouse`` to its own source tree whatever sys.path says; this removes
that redirect and puts TREE first, then checks that the package really comes from TREE.
"""
import runpy
import sys

tree, script = sys.argv[1], sys.argv[2]
sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != "ScikitBuildRedirectingFinder"]
sys.path.insert(0, tree)
import warehouse  # noqa: E402  (after the redirect is gone)
assert warehouse.__file__.startswith(tree + "/"), warehouse.__file__
sys.argv = sys.argv[2:]
runpy.run_path(script, run_name="__main__")
