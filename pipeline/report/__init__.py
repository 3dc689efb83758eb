"""HTML reports of the benchmark cases: ``build_reports(profile, data_dir, out_dir)``.

Profiles (``PROFILES``, data in ``data/report/profiles.toml``): ``quick`` (coarse, checks
the chain), ``default`` (paper resolution plus the dx sweeps), ``full`` (every sweep of
every scenario file).
"""
from .build import PEER_MATCH, build_reports, copy_reference, load_peers
from .runs import PROFILES, fallback_run_sweep, plan_jobs

__all__ = ["PROFILES", "PEER_MATCH", "build_reports", "copy_reference", "load_peers",
           "fallback_run_sweep", "plan_jobs"]
