"""Campaigns: many runs of a scenario with sampled and gridded variations, on a Dask cluster.

* :mod:`urvm.studies.campaign.spec` -- the typed campaign file (:class:`Campaign`), seeds, the run list;
* :mod:`urvm.studies.campaign.runner` -- :func:`run_campaign` (local or remote Dask cluster, resume,
  H-infinity designs shared per controller model, the compiled engine's runs in batches,
  ``results.parquet``);
* :mod:`urvm.studies.campaign.results` -- the part files and ``results.parquet`` (written by the
  runner, read by the report);
* :mod:`urvm.studies.campaign.report` -- ``report.md`` with distributions, worst cases and sensitivities.

Dask, pandas and pyarrow are needed only here (``pip install urvm[campaign]``); importing this
package does not import them. See docs/campaigns.md.
"""

from urvm.studies.campaign.spec import Campaign, GridAxis, RunSpec, Variation, expand_runs, list_campaigns, load_campaign

__all__ = [
    "Campaign",
    "GridAxis",
    "RunSpec",
    "Variation",
    "expand_runs",
    "list_campaigns",
    "load_campaign",
    "read_results",
    "run_campaign",
    "write_report",
]


def run_campaign(*args, **kwargs):
    """See :func:`urvm.studies.campaign.runner.run_campaign`."""
    from urvm.studies.campaign.runner import run_campaign as _run

    return _run(*args, **kwargs)


def read_results(path):
    """See :func:`urvm.studies.campaign.results.read_results`."""
    from urvm.studies.campaign.results import read_results as _read

    return _read(path)


def write_report(out_dir, table=None):
    """See :func:`urvm.studies.campaign.report.write_report`."""
    from urvm.studies.campaign.report import write_report as _write

    return _write(out_dir, table)
