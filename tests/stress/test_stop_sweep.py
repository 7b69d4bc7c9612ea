"""The fault sweep (`make stress`): SIGTERM, SIGINT and SIGUSR1 to the process group of a small
campaign of each task type (independent runs, shared growth paths, quasistatic chains) with -j 1
and -j 2, at delays from 0 to past the end of an uninterrupted campaign, with a CPU-bound process
running beside it so that start-up is slow (as on a busy node); and SIGKILL of one worker.

For every delay (tests/stop_trials.py): exit 0 with no traceback and what was stored equal to an
uninterrupted run, or, before the config was parsed, killed by the signal with nothing written;
then a re-run that completes the campaign bitwise. Each case prints its tally, and all of them
are written to $JAMSWEEP_SWEEP_LOG (default: stop-sweep.json in the pytest temporary root).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from stop_trials import CAMPAIGNS, kill_a_worker, reference, stop_trial

pytestmark = pytest.mark.stress

# fractions of the uninterrupted campaign's wall time (measured beside the hog, with the same
# -j): the start-up
# (before the config is parsed, the kernels' warm-up, workers starting), the work, and the end
FRACTIONS = (0.0, 0.03, 0.08, 0.15, 0.25, 0.4, 0.6, 0.8, 0.95, 1.1)
SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)


@pytest.fixture(scope="module")
def hog():
    """A CPU-bound process beside the campaign for the whole sweep."""
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    yield proc
    proc.kill()
    proc.wait()


@pytest.fixture(scope="module")
def refs(tmp_path_factory, hog):
    """Each kind's uninterrupted stored numbers and wall time with -j 1 and -j 2, beside the
    hog (the numbers are the same: `tests/test_stress.py` checks -j 1 against -j 2)."""
    return {
        (k, j): reference(tmp_path_factory.mktemp(f"ref-{k}-{j}"), k, j)
        for k in CAMPAIGNS
        for j in (1, 2)
    }


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = Path(os.environ.get("JAMSWEEP_SWEEP_LOG", tmp_path_factory.getbasetemp() / "sweep.json"))
    entries: list[dict] = []
    yield entries
    path.write_text(json.dumps(entries, indent=1))
    tally = Counter(e["outcome"] for e in entries)
    print(f"\nstop sweep: {len(entries)} trials, {dict(tally)} -> {path}")


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: signal.Signals(s).name)
@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("kind", list(CAMPAIGNS))
def test_a_stop_at_any_delay_ends_cleanly_and_resumes_bitwise(
    tmp_path, hog, refs, log, kind, jobs, sig
):
    ref, seconds = refs[kind, jobs]
    assert ref == refs[kind, 3 - jobs][0]
    outcomes = []
    for k, fraction in enumerate(FRACTIONS):
        delay = fraction * seconds
        directory = tmp_path / f"d{k}"
        directory.mkdir()
        ending = stop_trial(directory, kind, jobs, sig, ref, delay).ending
        outcomes.append(ending)
        log.append(
            dict(kind=kind, jobs=jobs, signal=signal.Signals(sig).name, delay=round(delay, 3),
                 campaign_seconds=round(seconds, 2), outcome=ending)
        )  # fmt: skip
    print(f"{kind} -j {jobs} {signal.Signals(sig).name}: {Counter(outcomes)}")


@pytest.mark.parametrize("kind", list(CAMPAIGNS))
def test_sigkill_of_one_worker_fails_cleanly_and_resumes(tmp_path, hog, refs, log, kind):
    kill_a_worker(tmp_path, kind, refs[kind, 2][0])
    log.append(dict(kind=kind, jobs=2, signal="SIGKILL (one worker)", outcome="failed cleanly"))
