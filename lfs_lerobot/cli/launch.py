"""Where a study's runs train: `launcher=local` (one after another in this process, the default),
`launcher=local_jobs` (each run a job of submitit's LocalExecutor, at most `max_jobs=` at once, on this
machine) or `launcher=slurm` (each run a SLURM job through submitit: an array job, `max_jobs=` of its
tasks at once).

The study's datasets and its oracle figure are made in the submitting process, before any job; a job
runs one `study.execute(spec)` of a picklable `RunSpec` (submitit's own payload, cloudpickled into
the jobs folder `<study>/jobs/`). A run never trains twice: while one trains it holds an exclusive lock,
`<run>.lock` beside its folder (released by the kernel when its process dies), and a submitted run has a
marker `<run>.job.json` (launcher, job id, where its logs are) until its job ends; a submission skips
the finished runs, those whose lock is held and those whose marker names a job still queued or running.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfs_lerobot.presets import PresetError

LAUNCHERS = ("local", "local_jobs", "slurm")
SLURM_KEYS = ("slurm_partition", "slurm_gpus_per_node", "slurm_cpus_per_task", "slurm_time_min")
DEFAULT_TIME_MIN = 24 * 60  # a job's wall-time limit (submitit's LocalExecutor's own default is 2 min)
DEFAULT_LOCAL_JOBS = 2
POLL_S = 1.0


@dataclass(frozen=True)
class Launch:
    """The launcher keys of `lerobot study`, parsed once."""

    launcher: str = "local"
    max_jobs: int | None = None  # concurrent jobs (local_jobs: default 2; slurm: the array's parallelism)
    wait: bool = True  # false (slurm only): return once the jobs are submitted
    partition: str | None = None
    gpus_per_node: int | None = None
    cpus_per_task: int | None = None
    time_min: int = DEFAULT_TIME_MIN

    @property
    def jobs(self) -> bool:
        return self.launcher != "local"


def launch_of(values: dict[str, str]) -> Launch:
    """The launcher keys (each value already checked by the command's table), checked together."""
    from lfs_lerobot.cli.args import as_bool

    launcher = values.get("launcher", "local")
    if launcher != "slurm":
        for key in (*SLURM_KEYS, "wait"):
            if key in values:
                raise PresetError(f"{key}={values[key]}: only with launcher=slurm (got launcher={launcher}).")
    if launcher == "local" and "max_jobs" in values:
        raise PresetError(f"max_jobs={values['max_jobs']}: only with launcher=local_jobs or slurm "
                          "(launcher=local trains one run at a time).")
    if launcher != "local":
        from lfs_lerobot.optional import require

        require("submitit")
    missing = [tool for tool in ("sbatch", "srun") if shutil.which(tool) is None]
    if launcher == "slurm" and missing:
        raise PresetError(f"launcher=slurm: no SLURM on this machine (no {' or '.join(missing)} on PATH); "
                          "submit from the cluster's login node, or run the same jobs here with "
                          "launcher=local_jobs.")
    return Launch(
        launcher=launcher,
        max_jobs=int(values["max_jobs"]) if "max_jobs" in values else
        (DEFAULT_LOCAL_JOBS if launcher == "local_jobs" else None),
        wait=as_bool(values, "wait", True),
        partition=values.get("slurm_partition"),
        gpus_per_node=int(values["slurm_gpus_per_node"]) if "slurm_gpus_per_node" in values else None,
        cpus_per_task=int(values["slurm_cpus_per_task"]) if "slurm_cpus_per_task" in values else None,
        time_min=int(values.get("slurm_time_min", DEFAULT_TIME_MIN)),
    )


# ----------------------------------------------------------------------------- lock and marker


def lock_path(run_dir: Path) -> Path:
    """Beside the run folder (LeRobot refuses to start a run in an existing folder)."""
    return run_dir.with_name(f"{run_dir.name}.lock")


def marker_path(run_dir: Path) -> Path:
    return run_dir.with_name(f"{run_dir.name}.job.json")


def run_lock(run_dir: Path):
    from filelock import FileLock

    run_dir.parent.mkdir(parents=True, exist_ok=True)
    return FileLock(str(lock_path(run_dir)))


def lock_held(run_dir: Path) -> bool:
    """Whether a process trains the run now (holds its lock)."""
    from filelock import Timeout

    if not lock_path(run_dir).exists():
        return False
    lock = run_lock(run_dir)
    try:
        lock.acquire(timeout=0)
    except Timeout:
        return True
    lock.release()
    return False


def write_marker(run_dir: Path, launcher: str, job_id: str, jobs_dir: Path) -> None:
    marker_path(run_dir).write_text(json.dumps({
        "launcher": launcher, "job_id": job_id, "jobs_dir": str(jobs_dir.resolve()),
        "host": socket.gethostname(), "submitted": time.time()}, indent=2))


def read_marker(run_dir: Path) -> dict[str, Any] | None:
    try:
        return json.loads(marker_path(run_dir).read_text())
    except (OSError, ValueError):
        return None


def clear_marker(run_dir: Path, job_id: str | None) -> None:
    """A job's own marker, at its end (a later job's marker stays)."""
    marker = read_marker(run_dir)
    if marker is not None and (job_id is None or marker.get("job_id") == job_id):
        marker_path(run_dir).unlink(missing_ok=True)


def job_alive(marker: dict[str, Any]) -> bool:
    """Whether the marker's job is still queued or running. A local job: its controller process on this
    host; a SLURM job: submitit's reading of sacct (a state it cannot read counts as alive: never twice)."""
    if marker.get("launcher") == "local_jobs":
        if marker.get("host") != socket.gethostname():
            return True  # another machine's local job: not ours to judge
        try:
            pid = int(marker["job_id"])
            os.kill(pid, 0)
        except (KeyError, ValueError, ProcessLookupError):
            return False
        except PermissionError:
            return True
        return not _zombie(pid)
    import submitit

    slurm_job = submitit.SlurmJob(folder=marker["jobs_dir"], job_id=str(marker["job_id"]))
    return not slurm_job.done(force_check=True)


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except OSError:
        return False


def busy(run_dir: Path) -> str | None:
    """Why the run must not be started now (it trains, or a job of it is queued), or None."""
    if lock_held(run_dir):
        return f"training in another process (its lock {lock_path(run_dir).name} is held)"
    marker = read_marker(run_dir)
    if marker is not None and job_alive(marker):
        return (f"{marker['launcher']} job {marker['job_id']} is queued or running "
                f"({marker_path(run_dir).name})")
    return None


# ----------------------------------------------------------------------------- executors


def executor(launch: Launch, jobs_dir: Path, name: str):
    """submitit's executor for `launch`, its logs and pickles in `jobs_dir` (SLURM's: a folder per job)."""
    import submitit

    if launch.launcher == "local_jobs":
        # One folder for every local job: with `%j`, the job's controller can start before submitit has
        # made the folder named by its process id, and then fails to open its log there (seen under load).
        ex = submitit.LocalExecutor(folder=str(jobs_dir))
        ex.update_parameters(timeout_min=launch.time_min)
        return ex
    ex = submitit.SlurmExecutor(folder=str(jobs_dir / "%j"))
    parameters: dict[str, Any] = {"job_name": name, "time": launch.time_min}
    if launch.partition:
        parameters["partition"] = launch.partition
    if launch.gpus_per_node is not None:
        parameters["gpus_per_node"] = launch.gpus_per_node
    if launch.cpus_per_task is not None:
        parameters["cpus_per_task"] = launch.cpus_per_task
    if launch.max_jobs is not None:
        parameters["array_parallelism"] = launch.max_jobs
    ex.update_parameters(**parameters)
    return ex


def job(execute: Callable[[Any], dict | None], spec) -> dict | None:
    """A job's payload: one run (`execute(spec)`: study.execute, pickled by reference), then its marker
    cleared."""
    import submitit

    from lfs_lerobot.plugin import register_all

    try:
        job_id = submitit.JobEnvironment().job_id  # SLURM: <array>_<task>; local: its controller's pid
    except RuntimeError:  # not in a submitit job (a test calling it directly)
        job_id = None
    register_all()
    try:
        return execute(spec)
    finally:
        clear_marker(spec.run_dir, job_id)


def submit(specs: list, launch: Launch, jobs_dir: Path, name: str,
           execute: Callable[[Any], dict | None]) -> list[tuple[Any, Any]]:
    """Submits a job of `execute(spec)` for each spec that is not busy; returns (spec, job) pairs.
    local_jobs keeps at most `max_jobs` running (and so waits for them); slurm hands the limit to the
    scheduler (an array job)."""
    todo = []
    for spec in specs:
        reason = busy(spec.run_dir)
        if reason:
            print(f"{spec.run_dir.name}: skipped, {reason}.", flush=True)
        else:
            todo.append(spec)
    if not todo:
        return []
    jobs_dir.mkdir(parents=True, exist_ok=True)
    ex = executor(launch, jobs_dir, name)
    submitted: list[tuple[Any, Any]] = []
    if launch.launcher == "slurm":
        with ex.batch():
            pending = [(spec, ex.submit(job, execute, spec)) for spec in todo]
        for spec, j in pending:
            write_marker(spec.run_dir, launch.launcher, j.job_id, jobs_dir)
            print(f"{spec.run_dir.name}: submitted, SLURM job {j.job_id}.", flush=True)
        _drop_staging(jobs_dir)
        return pending
    queue = list(todo)
    running: list[Any] = []
    while queue or running:
        running = [j for j in running if not j.done()]
        while queue and len(running) < (launch.max_jobs or DEFAULT_LOCAL_JOBS):
            spec = queue.pop(0)
            if busy(spec.run_dir):  # started elsewhere while this one waited its turn
                print(f"{spec.run_dir.name}: skipped, {busy(spec.run_dir)}.", flush=True)
                continue
            j = ex.submit(job, execute, spec)
            write_marker(spec.run_dir, launch.launcher, j.job_id, jobs_dir)
            print(f"{spec.run_dir.name}: started, local job {j.job_id} (log {j.paths.stdout}).", flush=True)
            submitted.append((spec, j))
            running.append(j)
        if queue or running:
            time.sleep(POLL_S)
    _drop_staging(jobs_dir)
    return submitted


def _drop_staging(jobs_dir: Path) -> None:
    """submitit stages a submission under the literal `%j` folder before the job id is known."""
    with contextlib.suppress(OSError):
        (jobs_dir / "%j").rmdir()


def wait(submitted: list[tuple[Any, Any]]) -> list[str]:
    """Waits for every job; the failed ones, each `<run>: <error> (log: <path>)`."""
    failed = []
    for spec, j in submitted:
        while not j.done():
            time.sleep(POLL_S)
        error = j.exception()
        if error is not None:
            last = str(error).strip().splitlines()[-1] if str(error).strip() else type(error).__name__
            failed.append(f"{spec.run_dir.name}: {last} (log: {j.paths.stderr})")
    return failed
