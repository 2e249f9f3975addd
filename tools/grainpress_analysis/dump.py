"""Reads a LAMMPS text dump as core/io/lammps_dump.cpp writes it (and LAMMPS's
`dump custom`): the last frame, columns looked up by name, so an extra or
reordered column does not matter. Box bounds in d; `excess` is each
particle's average bond excess strain above eps_p (dimensionless, Fig. 2)."""
from dataclasses import dataclass
from typing import Dict

import numpy as np


class DumpError(ValueError):
    """A malformed dump: the message names the file, the line and what is wrong."""


@dataclass
class Frame:
    step: int
    lo: np.ndarray              # box lower corner (orthogonal bounds, or the tilted cell's bounding box), d
    hi: np.ndarray              # upper corner, d
    columns: Dict[str, np.ndarray]

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0


def read_last_frame(path: str) -> Frame:
    with open(path) as f:
        lines = f.read().splitlines()
    frame = None
    i = 0
    n_lines = len(lines)

    def need(k, what):
        if k >= n_lines:
            raise DumpError(f"{path}:{k + 1}: file ends where {what} was expected")
        return lines[k]

    while i < n_lines:
        if not lines[i].strip():
            i += 1
            continue
        if not lines[i].startswith("ITEM: TIMESTEP"):
            raise DumpError(f"{path}:{i + 1}: expected 'ITEM: TIMESTEP', found {lines[i][:40]!r}")
        try:
            step = int(need(i + 1, "the timestep").split()[0])
        except (ValueError, IndexError):
            raise DumpError(f"{path}:{i + 2}: timestep is not an integer") from None
        if not need(i + 2, "ITEM: NUMBER OF ATOMS").startswith("ITEM: NUMBER OF ATOMS"):
            raise DumpError(f"{path}:{i + 3}: expected 'ITEM: NUMBER OF ATOMS'")
        try:
            n = int(need(i + 3, "the number of atoms").split()[0])
        except (ValueError, IndexError):
            raise DumpError(f"{path}:{i + 4}: number of atoms is not an integer") from None
        if n < 0:
            raise DumpError(f"{path}:{i + 4}: negative number of atoms")
        if not need(i + 4, "ITEM: BOX BOUNDS").startswith("ITEM: BOX BOUNDS"):
            raise DumpError(f"{path}:{i + 5}: expected 'ITEM: BOX BOUNDS'")
        lo, hi = np.zeros(3), np.zeros(3)
        for k in range(3):
            try:
                v = [float(t) for t in need(i + 5 + k, "a box bound").split()]
                lo[k], hi[k] = v[0], v[1]
            except (ValueError, IndexError):
                raise DumpError(f"{path}:{i + 6 + k}: box bound is not 'lo hi [tilt]'") from None
        head = need(i + 8, "ITEM: ATOMS")
        if not head.startswith("ITEM: ATOMS"):
            raise DumpError(f"{path}:{i + 9}: expected 'ITEM: ATOMS ...'")
        names = head.split()[2:]
        for want in ("x", "y", "z"):
            if want not in names:
                raise DumpError(f"{path}:{i + 9}: no column '{want}' in {' '.join(names)}")
        start = i + 9
        if start + n > n_lines:
            raise DumpError(f"{path}:{n_lines}: file ends after {n_lines - start} of {n} atoms")
        try:
            data = np.array([l.split() for l in lines[start:start + n]], dtype=float).reshape(n, -1)
        except ValueError:
            for k in range(start, start + n):
                parts = lines[k].split()
                if len(parts) != len(names):
                    raise DumpError(f"{path}:{k + 1}: {len(parts)} values, the header names {len(names)}") from None
                try:
                    [float(t) for t in parts]
                except ValueError:
                    raise DumpError(f"{path}:{k + 1}: a value is not a number") from None
            raise
        if n and data.shape[1] != len(names):
            raise DumpError(f"{path}:{start + 1}: {data.shape[1]} values per atom, the header names {len(names)}")
        frame = Frame(step, lo, hi, {name: data[:, k] if n else np.empty(0) for k, name in enumerate(names)})
        i = start + n
    if frame is None:
        raise DumpError(f"{path}:1: no frame in the file")
    return frame
