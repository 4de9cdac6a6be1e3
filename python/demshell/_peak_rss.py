"""Run the ``lammps`` wheel's LAMMPS binary and report its peak resident set size.

``python -m demshell._peak_rss ARGS`` does what the wheel's ``lmp`` launcher does (its
import of :mod:`lammps.executable` puts the MPI library on ``LD_LIBRARY_PATH`` and the
plugin folders on ``LAMMPS_PLUGIN_PATH``), then runs the binary with ARGS as its own
child. When the binary ends it prints ``demshell-peak-rss-kib PID KIB`` on standard error:
the binary's own peak RSS (``ru_maxrss`` that ``wait4`` returns for it, in KiB), without
the launcher's Python. Under ``mpirun`` every rank runs one and prints its own line.
"""

from __future__ import annotations

import os
import sys

#: start of the line this wrapper prints on standard error
MARKER = "demshell-peak-rss-kib"


def main(argv: list[str]) -> int:
    """Run the LAMMPS binary with `argv`; return its exit status."""
    from lammps import executable

    binary = os.path.join(executable.ROOT_DIR, "lmp")
    # posix_spawn keeps inherited descriptors, so an MPI rank still reaches its PMI socket
    pid = os.posix_spawn(binary, [binary, *argv], os.environ)
    _, status, usage = os.wait4(pid, 0)
    # one write, so that lines of ranks forwarded together stay whole
    sys.stderr.write(f"\n{MARKER} {pid} {usage.ru_maxrss}\n")
    sys.stderr.flush()
    return os.waitstatus_to_exitcode(status)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
