"""Run LAMMPS decks and read their logs."""

from __future__ import annotations

import functools
import numbers
import os
import re
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

# ``np`` is the MPI rank count in run_lammps, so numpy keeps its full name.
import numpy

__all__ = ["LammpsError", "TimestepEstimate", "parse_thermo", "run_lammps", "timestep_estimate",
           "scene_cost", "timing_breakdown", "timing_figures", "venv_bin"]

_ERROR_LINE = re.compile(r"^\s*ERROR\b.*$", re.MULTILINE)


class LammpsError(RuntimeError):
    """A LAMMPS run failed or reported an ERROR.

    Attributes
    ----------
    returncode : int
        Exit status of the process.
    stdout, stderr : str
        Captured output.
    error_line : str
        The LAMMPS ``ERROR ...`` line(s), newline separated; empty if LAMMPS
        printed none.
    """

    def __init__(self, message: str, *, returncode: int, stdout: str, stderr: str, error_line: str) -> None:
        super().__init__(message)
        self.returncode = returncode
        self.stdout = stdout
        self.stderr = stderr
        self.error_line = error_line


def venv_bin() -> Path:
    """Directory holding the current interpreter's scripts (``lmp``, ``mpirun``).

    Returns
    -------
    pathlib.Path
        ``Path(sys.executable).parent``.
    """
    return Path(sys.executable).parent


def _format_value(value: object) -> str:
    # Floats must reach LAMMPS unrounded.
    return repr(value) if isinstance(value, float) else str(value)


@functools.lru_cache(maxsize=None)
def _wheel_lammps() -> tuple[str, dict[str, str]] | None:
    """The LAMMPS binary of the ``lammps`` wheel and the environment its ``lmp`` wrapper
    would give it (the ``lammps.plugins`` entry points' folders on LAMMPS_PLUGIN_PATH, the
    ``mpich`` wheel's library folder on LD_LIBRARY_PATH), so that runs skip the wrapper's
    Python start-up (0.3-0.6 s a process); None when a piece is missing (then the
    environment's ``lmp`` runs)."""
    try:
        from importlib import metadata
        from importlib.util import find_spec

        spec = find_spec("lammps")
        binary = Path(spec.submodule_search_locations[0]) / "lmp"
        plugins = [str(ep.load()()) for ep in metadata.entry_points(group="lammps.plugins")]
        mpi = [f for f in metadata.files("mpich") or [] if "libmpi.so" in str(f)]
        if not (binary.is_file() and mpi):
            return None
    except Exception:      # noqa: BLE001 - any failure: the wrapper does the same job
        return None
    extra = {"LD_LIBRARY_PATH": str(Path(mpi[0].locate()).parent)}
    if plugins:
        extra["LAMMPS_PLUGIN_PATH"] = ":".join(plugins)
    return str(binary), extra


def _command(deck: Path, np: int, variables: dict[str, object], log: Path | None,
             launcher: Sequence[str] | None = None) -> list[str]:
    # absolute, because LAMMPS runs in its own working directory
    wheel = _wheel_lammps()
    default = [wheel[0]] if wheel else [str(venv_bin() / "lmp")]
    cmd = [*(launcher or default), "-in", str(Path(deck).resolve())]
    for name, value in variables.items():
        if not name or any(c.isspace() for c in name):
            raise ValueError(f"LAMMPS variable name must be non-empty without whitespace, got {name!r}")
        cmd += ["-var", name, _format_value(value)]
    if log is not None:
        cmd += ["-log", str(Path(log).resolve())]
    if np > 1:
        cmd = [str(venv_bin() / "mpirun"), "-np", str(int(np)), *cmd]
    return cmd


def _mpi_environment(np: int) -> dict[str, str]:
    """The wheel's LAMMPS environment (see _wheel_lammps); and as MPICH busy-polls while
    it waits, with more ranks than cores, waiting ranks yield the processor (else they
    starve the rank that has work)."""
    env = dict(os.environ)
    wheel = _wheel_lammps()
    if wheel:
        for name, value in wheel[1].items():
            env[name] = ":".join(filter(None, [value, env.get(name, "")]))
    if np > (os.cpu_count() or 1):
        env.setdefault("MPIR_CVAR_CH4_PROGRESS_THROTTLE", "1")
        env.setdefault("MPIR_CVAR_ENABLE_HEAVY_YIELD", "1")
    return env


def run_lammps(
    deck: Path,
    *,
    np: int = 1,
    cwd: str | Path | None = None,
    variables: dict[str, object] | None = None,
    log: Path | None = None,
    timeout: float | None = None,
    check: bool = True,
    launcher: Sequence[str] | None = None,
) -> subprocess.CompletedProcess:
    """Run ``lmp -in deck`` from the current virtual environment (the wheel's LAMMPS
    binary directly, with the environment its ``lmp`` wrapper gives it).

    Parameters
    ----------
    deck : pathlib.Path
        Input deck, relative to `cwd` if not absolute.
    np : int, optional
        MPI ranks; above 1 the run goes through ``mpirun -np``.
    cwd : str or pathlib.Path, optional
        Working directory of the run.
    variables : dict of str to object, optional
        Passed as ``-var name value``; floats at full precision.
    log : pathlib.Path, optional
        LAMMPS log file (``-log``); LAMMPS' default ``log.lammps`` if None.
    timeout : float, optional
        Seconds before the run is killed.
    check : bool, optional
        Raise `LammpsError` on a nonzero exit status or an ``ERROR`` line.
    launcher : sequence of str, optional
        Command that starts one LAMMPS process in place of the environment's ``lmp``
        (each rank runs it under ``mpirun``), for example a wrapper that measures it.

    Returns
    -------
    subprocess.CompletedProcess
        With text `stdout` and `stderr`.

    Raises
    ------
    LammpsError
        If `check` and the run failed.
    ValueError
        If `np` is not a positive integer or a variable name is invalid.
    FileNotFoundError
        If ``lmp`` (or ``mpirun``) is not in `venv_bin`.
    subprocess.TimeoutExpired
        If the run exceeds `timeout`.
    """
    if isinstance(np, bool) or not isinstance(np, numbers.Integral) or np < 1:
        raise ValueError(f"np must be an integer >= 1, got {np!r}")
    cmd = _command(Path(deck), np, variables or {}, log, launcher)
    default = [] if launcher or _wheel_lammps() else [venv_bin() / "lmp"]
    for exe in default + ([venv_bin() / "mpirun"] if np > 1 else []):
        if not exe.is_file():
            raise FileNotFoundError(f"{exe} not found; is LAMMPS installed in this environment?")
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          check=False, env=_mpi_environment(np))
    if check:
        _check(proc, deck)
    return proc


def run_lammps_streaming(deck: Path, *, np: int = 1, cwd: str | Path | None = None,
                         total_time: float, progress: bool = True, log: Path | None = None,
                         time_column: int = 1,
                         status: tuple[int, str] | None = None) -> str:
    """Run LAMMPS like :func:`run_lammps`, showing a progress bar of simulated time.

    Thermo rows are read as they come; column `time_column` is the simulated time
    (the decks of :mod:`demshell.scenes` print ``step time ...``), and `status`
    (column, format) adds one more column beside the bar, e.g. ``(3, "wall {:.1f} m/s")``
    for a run that ends before `total_time`. In a terminal the bar updates in place;
    outside one (output piped to a file or a CI log) it prints a plain line every
    :data:`PLAIN_PROGRESS_STEP` of the run instead of thousands of carriage-return
    updates. Returns the screen output; raises :class:`LammpsError` as
    :func:`run_lammps` does.
    """
    from tqdm import tqdm

    cmd = _command(Path(deck), np, {}, log)
    lines = []
    tty = sys.stderr.isatty()
    bar_class = tqdm if tty else _PlainProgress
    with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, env=_mpi_environment(np)) as proc, \
            bar_class(total=total_time * 1e3, unit="ms", disable=not progress,
                      bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} ms simulated [{elapsed}<{remaining}]") as bar:
        for line in proc.stdout:
            lines.append(line)
            fields = line.split()
            if len(fields) > time_column and fields[0].isdigit():
                try:
                    now = float(fields[time_column]) * 1e3
                except ValueError:
                    continue
                bar.update(max(min(now, bar.total) - bar.n, 0.0))
                if status and len(fields) > status[0]:
                    bar.set_postfix_str(status[1].format(float(fields[status[0]])), refresh=False)
        stderr = proc.stderr.read()
    completed = subprocess.CompletedProcess(cmd, proc.returncode, "".join(lines), stderr)
    _check(completed, Path(deck))
    return completed.stdout


#: outside a terminal, the progress of a run is printed as a line per this fraction
PLAIN_PROGRESS_STEP = 0.05


class _PlainProgress:
    """A stand-in for tqdm outside a terminal: a plain line on stderr every
    PLAIN_PROGRESS_STEP of the total (and at the end), no carriage returns."""

    def __init__(self, *, total: float, disable: bool = False, **_: object) -> None:
        import time

        self.total, self.n, self.disable = total, 0.0, disable
        self.next = PLAIN_PROGRESS_STEP * total
        self.postfix = ""
        self.start = time.perf_counter()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        if not self.disable and self.n < self.next:
            self._print()

    def update(self, amount: float) -> None:
        self.n += amount
        if not self.disable and self.n >= self.next:
            self._print()
            while self.next <= self.n:
                self.next += PLAIN_PROGRESS_STEP * self.total

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = text

    def _print(self) -> None:
        import time

        share = self.n / self.total if self.total else 1.0
        extra = f", {self.postfix}" if self.postfix else ""
        print(f"{100 * share:5.1f} % {self.n:.4g}/{self.total:.4g} ms simulated, "
              f"{time.perf_counter() - self.start:.1f} s{extra}", file=sys.stderr, flush=True)


def _check(proc: subprocess.CompletedProcess, deck: Path) -> None:
    # LAMMPS may exit 0 after an ERROR (e.g. via a python or plugin path), so
    # both the status and the output decide.
    lines = _ERROR_LINE.findall(proc.stdout) + _ERROR_LINE.findall(proc.stderr)
    error_line = "\n".join(dict.fromkeys(line.strip() for line in lines))  # ranks repeat errors
    if proc.returncode == 0 and not error_line:
        return
    detail = error_line or _tail(proc.stderr or proc.stdout)
    raise LammpsError(
        f"LAMMPS run of {deck} failed (exit status {proc.returncode}):\n{detail}",
        returncode=proc.returncode,
        stdout=proc.stdout,
        stderr=proc.stderr,
        error_line=error_line,
    )


def _tail(text: str, lines: int = 10) -> str:
    return "\n".join(text.strip().splitlines()[-lines:]) or "(no output)"


def parse_thermo(log_text: str) -> list[dict[str, numpy.ndarray]]:
    """Thermo output of every run in a LAMMPS log.

    A block starts at a header line beginning with ``Step`` and ends at
    ``Loop time``; lines in between that are not a full row of numbers (such
    as warnings) are skipped. A final block cut off without ``Loop time``
    (a crashed run) is kept.

    Parameters
    ----------
    log_text : str
        Log file or screen output.

    Returns
    -------
    list of dict of str to numpy.ndarray
        One dict per run mapping column name to float values.
    """
    runs: list[dict[str, numpy.ndarray]] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    for line in log_text.splitlines():
        fields = line.split()
        if header is None:
            if fields and fields[0] == "Step":
                header, rows = fields, []
            continue
        if line.startswith("Loop time"):
            runs.append(_columns(header, rows))
            header = None
            continue
        if len(fields) == len(header):
            try:
                rows.append([float(f) for f in fields])
            except ValueError:
                pass  # a non-numeric line of the same width, e.g. a warning
    if header is not None:
        runs.append(_columns(header, rows))
    return runs


def _columns(header: list[str], rows: list[list[float]]) -> dict[str, numpy.ndarray]:
    table = numpy.asarray(rows, dtype=float).reshape(len(rows), len(header))
    return {name: table[:, k].copy() for k, name in enumerate(header)}


def timing_breakdown(log_text: str, *, statistic: str = "avg") -> list[dict[str, float]]:
    """Section times from every "MPI task timing breakdown" table.

    Parameters
    ----------
    log_text : str
        Log file or screen output.
    statistic : {"avg", "min", "max"}, optional
        Which column: the average over MPI ranks (default), or the least or largest
        rank's time (``Other`` has only the average; it is left out of the others).

    Returns
    -------
    list of dict of str to float
        One dict per run mapping section (``Pair``, ``Bond``, ``Neigh``,
        ``Comm``, ``Output``, ``Modify``, ``Other``, ...) to its time (s).
    """
    columns = {"min": 1, "avg": 2, "max": 3}
    if statistic not in columns:
        raise ValueError(f"statistic = {statistic!r}: expected one of {sorted(columns)}")
    column = columns[statistic]
    tables: list[dict[str, float]] = []
    current: dict[str, float] | None = None
    for line in log_text.splitlines():
        if line.startswith("MPI task timing breakdown"):
            current = {}
            tables.append(current)
            continue
        if current is None:
            continue
        parts = [p.strip() for p in line.split("|")]
        if len(parts) < 3:
            if not line.strip():
                current = None  # the table ends at the first blank line
            continue  # the dashed rule under the column titles
        if parts[0] == "Section":
            continue
        if parts[column]:
            current[parts[0]] = float(parts[column])
    return tables


_LOOP_TIME = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps", re.MULTILINE)


def timing_figures(log_text: str, *, bonds: int, particles: int, steps: int,
                   ranks: int, run: int = -1) -> dict[str, float]:
    """Cost figures of a run in a LAMMPS log, the last by default (the figures of
    :mod:`demshell.cost`; its flow decks' timed run is the last but one, ``run=-2``).

    Parameters
    ----------
    log_text : str
        Screen output or log of the run.
    bonds, particles : int
        Bonds and particles of the whole system.
    steps : int
        Steps of the last run.
    ranks : int
        MPI ranks of the run.
    run : int, optional
        Which run of the log (Python index over its timing tables).

    Returns
    -------
    dict
        ``ns_per_bond_step`` (Bond time, averaged over ranks, x ranks / (bonds x steps)),
        ``particle_steps_per_s`` (particles x steps / loop time), ``integrator_share``
        (Modify time / loop time), ``loop_time_s``.

    Raises
    ------
    ValueError
        If the log has no timing breakdown, or its last loop ran another number of steps
        or ranks than given.
    """
    tables = timing_breakdown(log_text)
    loops = _LOOP_TIME.findall(log_text)
    if not tables or not loops:
        raise ValueError("the log has no 'Loop time' line and timing breakdown")
    loop, procs, loop_steps = (float(loops[run][0]), int(loops[run][1]), int(loops[run][2]))
    if (procs, loop_steps) != (ranks, steps):
        which = "last" if run == -1 else f"[{run}]"
        raise ValueError(f"the {which} run was {loop_steps} steps on {procs} procs, expected "
                         f"{steps} steps on {ranks}")
    table = tables[run]
    return {
        "ns_per_bond_step": table["Bond"] * ranks / (bonds * steps) * 1e9,
        "particle_steps_per_s": particles * steps / loop,
        "integrator_share": table["Modify"] / loop,
        "loop_time_s": loop,
    }


_BOND_COUNT = re.compile(r"^\s*(\d+) bonds\s*$", re.MULTILINE)


def scene_cost(log_text: str, *, particles: int) -> dict[str, float]:
    """Cost of a whole scene run (every run command of its log together), for the
    impact reports: the same figures as :func:`timing_figures`, in the regime the scene
    really runs in.

    Returns
    -------
    dict
        ``ns_per_bond_step`` (Bond time averaged over ranks x ranks / (bonds x steps),
        bonds as ``read_data`` counted them), ``ns_per_particle_step`` (loop time x ranks
        / (particles x steps): core time per particle-step, the whole step),
        ``particle_steps_per_s`` (wall clock), ``bond_rank_spread`` ((largest - least
        rank's Bond time) / average; summed over runs, exact for a one-run deck),
        the loop-time shares ``bond_share``, ``comm_share``, ``modify_share``,
        ``output_share``, and ``steps``, ``ranks``, ``loop_time_s``.

    Raises
    ------
    ValueError
        If the log has no timing breakdown or no bond count.
    """
    loops = _LOOP_TIME.findall(log_text)
    tables = {k: timing_breakdown(log_text, statistic=k) for k in ("avg", "min", "max")}
    bonds = _BOND_COUNT.findall(log_text)
    if not loops or not tables["avg"] or not bonds:
        raise ValueError("the log has no 'Loop time' line, timing breakdown or bond count")
    loop = sum(float(t) for t, _, _ in loops)
    steps = sum(int(n) for _, _, n in loops)
    ranks = int(loops[-1][1])
    total = {k: {name: sum(t.get(name, 0.0) for t in rows) for name in rows[0]}
             for k, rows in tables.items()}
    bond = total["avg"]["Bond"]
    return {
        "ns_per_bond_step": bond * ranks / (int(bonds[0]) * steps) * 1e9,
        "ns_per_particle_step": loop * ranks / (particles * steps) * 1e9,
        "particle_steps_per_s": particles * steps / loop,
        "bond_rank_spread": (total["max"]["Bond"] - total["min"]["Bond"]) / bond if bond > 0 else 0.0,
        **{f"{name.lower()}_share": total["avg"].get(name, 0.0) / loop
           for name in ("Bond", "Comm", "Modify", "Output")},
        "steps": steps,
        "ranks": ranks,
        "loop_time_s": loop,
    }


@dataclass(frozen=True)
class TimestepEstimate:
    """What ``fix dem/shell/timestep`` found at the setup of a run (its scalar and vector)."""

    critical: float       # estimated critical time step (largest frequency by Lanczos)
    gershgorin: float     # the bonds' Gershgorin bound beside it
    timestep: float       # the time step the fix set: its fraction of the estimate
    iterations: int       # Lanczos iterations
    contacts: int         # atoms with contact stiffness in the estimate
    seconds: float        # wall time of the estimate


_RUN_LINE = re.compile(r"^\s*run\s", re.IGNORECASE)
_OUTPUT_LINE = re.compile(r"^\s*(dump|dump_modify|undump|write_dump|write_data|write_restart)\s")


def timestep_estimate(deck: Path, *, fix_id: str = "timestep") -> TimestepEstimate:
    """Ask LAMMPS for the critical time step of a deck at the start of its first run.

    The deck's commands before its first ``run`` (without output commands) run in this
    process, from the deck's folder, on one rank, followed by ``run 0``; the estimate is
    the one ``fix dem/shell/timestep`` (ID `fix_id`, added with fraction 1 if the deck
    has none) makes at that setup, which is the same on any number of ranks.
    """
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR, lammps

    deck = Path(deck).resolve()
    commands = []
    for line in deck.read_text().splitlines():
        if _RUN_LINE.match(line):
            break
        if not _OUTPUT_LINE.match(line):
            commands.append(line)
    if not any(re.match(rf"^\s*fix\s+{re.escape(fix_id)}\s+\S+\s+dem/shell/timestep\b", c) for c in commands):
        commands.append(f"fix {fix_id} all dem/shell/timestep 1.0")
    here = Path.cwd()
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        os.chdir(deck.parent)
        lmp.commands_list(commands + ["run 0 post no"])
        scalar = lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
        vector = [lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(7)]
    finally:
        os.chdir(here)
        lmp.close()
    return TimestepEstimate(critical=scalar, gershgorin=vector[1], timestep=vector[2],
                            iterations=int(vector[3]), contacts=int(vector[4]), seconds=vector[6])
