"""Checkpoints, dumps and data files the built binary writes, read by the
standard readers a new user tries: h5py and MDAnalysis on a checkpoint,
MDAnalysis on the dump, MDAnalysis's DATAParser and ASE on the exported data
file, and `grainpress md` on the exported data file.

Needs the binary: the ctest "unit: standard readers on the binary's files"
sets GRAINPRESS_BINARY (tests/CMakeLists.txt); under plain `unittest
discover` (the "unit: python analysis" ctest) it is skipped. Needs Debian's
python3-h5py, python3-mdanalysis and python3-ase.
"""
import importlib
import os
import shutil
import subprocess
import tempfile
import unittest
import warnings

import numpy as np

BINARY = os.environ.get("GRAINPRESS_BINARY")

# A compaction of a small bulk solid (79 particles), a checkpoint at its start
# and one at its end (step 100, box compacted, origin moved off 0).
CAMPAIGN = """name: readers
scene:
  bulk:
    side: 4.0
effects: [bonds, plasticity, contacts, contact_cubic, damping]
sweep:
  eps_p: [0.02]
  seeds: [3]
protocol:
  dt: 0.1
  schedule:
    - {rate: 2.0e-3}
  stop:
    volumetric_strain: 0.05
  thermo_every: 50
checkpoint:
  every_seconds: 900
  every_strain: 0.02
  keep: 3
"""


def read_dump(path):
    """The one frame of a grainpress dump: first line, box bounds, columns by name."""
    with open(path) as f:
        lines = f.read().splitlines()
    cols = lines[8].split()[2:]
    rows = np.array([[float(w) for w in l.split()] for l in lines[9:]])
    return lines[0], {c: rows[:, k] for k, c in enumerate(cols)}


@unittest.skipUnless(BINARY, "GRAINPRESS_BINARY not set (run by its own ctest)")
class StandardReaders(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for name in ("h5py", "MDAnalysis", "ase"):
            importlib.import_module(name)  # a missing package fails here, named

        cls.dir = tempfile.mkdtemp(prefix="gp_readers_")
        yaml = os.path.join(cls.dir, "readers.yaml")
        with open(yaml, "w") as f:
            f.write(CAMPAIGN)
        work = os.path.join(cls.dir, "work")
        run = subprocess.run([BINARY, "run", yaml, "--workdir", work, "--threads", "1"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError("grainpress run failed:\n" + run.stdout + run.stderr)
        ckdir = os.path.join(work, "checkpoints")
        cls.checkpoint = os.path.join(ckdir, sorted(os.listdir(ckdir))[-1])  # the newest: step 100
        cls.dump = os.path.join(cls.dir, "state.dump")
        cls.data = os.path.join(cls.dir, "state.data")
        for out in (cls.dump, cls.data):
            subprocess.run([BINARY, "export", "--checkpoint", cls.checkpoint, "--out", out], check=True,
                           capture_output=True)
        cls.version = subprocess.run([BINARY, "--version"], check=True, capture_output=True,
                                     text=True).stdout.strip()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def h5(self):
        import h5py
        f = h5py.File(self.checkpoint, "r")
        self.addCleanup(f.close)
        return f

    def test_h5py_sees_ids_ascending_and_positions_relative_to_the_origin(self):
        f = self.h5()
        ids = f["/particles/all/id"][:]
        self.assertTrue(np.all(np.diff(ids) > 0))
        lo = f["/grainpress/box"].attrs["lo_l_tilt"][:3]
        self.assertTrue(np.all(lo != 0))  # the test means something only with an origin off 0
        pos = f["/particles/all/position/value"][0]
        edges = f["/particles/all/box/edges/value"][0]
        # wrapped at the last contact-list build: inside the cell up to the skin
        frac = np.linalg.solve(edges.T, pos.T).T
        skin = f["/grainpress/contacts"].attrs["skin"]
        self.assertTrue(np.all(frac > -skin / edges[0, 0]) and np.all(frac < 1 + skin / edges[0, 0]))

    def test_h5md_positions_match_the_dump_per_id(self):
        f = self.h5()
        ids = f["/particles/all/id"][:]
        lo = f["/grainpress/box"].attrs["lo_l_tilt"][:3]
        edges = f["/particles/all/box/edges/value"][0]
        unwrapped_h5 = f["/particles/all/position/value"][0] + f["/particles/all/image/value"][0] @ edges
        first, d = read_dump(self.dump)
        order = np.argsort(d["id"])
        self.assertTrue(np.array_equal(d["id"][order], ids))
        x = np.stack([d["x"], d["y"], d["z"]], axis=1)[order]
        im = np.stack([d["ix"], d["iy"], d["iz"]], axis=1)[order]
        unwrapped_dump = x + im @ edges - lo
        # the same doubles up to one subtraction of lo and the wrapping's added
        # periods: a few ulps of |x| <= ~10 d, far below the 1e-12
        np.testing.assert_allclose(unwrapped_h5, unwrapped_dump, rtol=0, atol=1e-12)
        # velocities and forces are copied, and %.17g reads back exactly
        v = np.stack([d["vx"], d["vy"], d["vz"]], axis=1)[order]
        self.assertTrue(np.array_equal(v, f["/particles/all/velocity/value"][0]))
        fo = np.stack([d["fx"], d["fy"], d["fz"]], axis=1)[order]
        self.assertTrue(np.array_equal(fo, f["/particles/all/force/value"][0]))

    def test_mdanalysis_attaches_each_row_to_the_atom_of_its_id(self):
        import MDAnalysis as mda
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # the topology from the exported data file (atoms by id), the
            # coordinates from the checkpoint; reduced units: convert_units=False
            u = mda.Universe(self.data, self.checkpoint, format="H5MD", convert_units=False,
                             atom_style="id resid type x y z")
        f = self.h5()
        lo = f["/grainpress/box"].attrs["lo_l_tilt"][:3]
        edges = f["/particles/all/box/edges/value"][0]
        _, d = read_dump(self.dump)
        by_id = {int(i): k for k, i in enumerate(d["id"])}
        rows = [by_id[int(i)] for i in u.atoms.ids]
        dump_x = np.stack([d["x"], d["y"], d["z"]], axis=1)[rows] - lo
        diff = u.atoms.positions.astype(np.float64) - dump_x
        frac = np.linalg.solve(edges.T, diff.T).T
        frac -= np.round(frac)  # the two may be wrapped into different periods
        diff = frac @ edges
        # MDAnalysis holds coordinates as float32: 2 float32 ulps of the largest coordinate
        tol = 2 * np.finfo(np.float32).eps * np.abs(dump_x).max()
        self.assertLess(np.abs(diff).max(), tol)
        self.assertTrue(np.array_equal(u.atoms.resids, [int(g) for g in d["mol"][rows]]))

    def test_every_elements_step_and_time_are_hard_links_to_positions(self):
        f = self.h5()
        for name in ("velocity", "force", "image", "box/edges"):
            for t in ("step", "time"):
                self.assertEqual(f[f"/particles/all/{name}/{t}"], f[f"/particles/all/position/{t}"], name + "/" + t)

    def test_the_files_carry_the_version_of_grainpress_version(self):
        self.assertTrue(self.version.startswith("grainpress "))
        v = self.version[len("grainpress "):]
        f = self.h5()
        self.assertEqual(f["/h5md/creator"].attrs["version"].decode(), v)
        first, _ = read_dump(self.dump)
        self.assertEqual(first, "ITEM: TIMESTEP # grainpress " + v)
        with open(self.data) as fd:
            self.assertIn("grainpress " + v + ",", fd.readline())

    def test_mdanalysis_reads_the_dump_with_its_version_comment(self):
        import MDAnalysis as mda
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            u = mda.Universe(self.data, self.dump, format="LAMMPSDUMP", atom_style="id resid type x y z")
        self.assertEqual(u.trajectory.n_frames, 1)
        self.assertEqual(u.atoms.n_atoms, len(self.h5()["/particles/all/id"]))

    def test_the_data_file_loads_with_its_bonds_in_mdanalysis_and_ase(self):
        import MDAnalysis as mda
        import ase.io
        f = self.h5()
        ids = f["/particles/all/id"][:]
        bonds = {tuple(sorted(map(int, b))) for b in f["/connectivity/all_bonds"][:]}
        # each Bonds line carries its bond's r0, e_p and flag after a '#',
        # which the readers must skip
        with open(self.data) as fd:
            lines = fd.read().splitlines()
        start = next(k for k, l in enumerate(lines) if l.startswith("Bonds"))
        entries = [l for l in lines[start + 1:] if l.strip()]
        self.assertEqual(len(entries), len(bonds))
        self.assertTrue(all(len(l.split("#")[1].split()) == 3 for l in entries))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            u = mda.Universe(self.data, atom_style="id resid type x y z")
        self.assertEqual(len(u.atoms), len(ids))
        self.assertEqual({tuple(sorted(map(int, b.atoms.ids))) for b in u.bonds}, bonds)
        a = ase.io.read(self.data, format="lammps-data", style="bond")
        self.assertEqual(len(a), len(ids))
        ase_bonds = set()
        for k, entry in enumerate(a.arrays["bonds"]):
            if entry == "_":
                continue
            for part in entry.split(","):
                j = int(part.split("(")[0])
                ase_bonds.add(tuple(sorted((int(a.arrays["id"][k]), int(a.arrays["id"][j])))))
        self.assertEqual(ase_bonds, bonds)

    def test_grainpress_md_continues_from_the_data_file_with_the_same_box_and_kinetic_energy(self):
        run = subprocess.run([BINARY, "md", "--data", self.data, "--steps", "0"], capture_output=True, text=True)
        self.assertEqual(run.returncode, 0, run.stderr)
        head, row = [l.split() for l in run.stdout.splitlines()[:2]]
        col = dict(zip(head, map(float, row)))
        f = self.h5()
        lx, ly, lz = f["/grainpress/box"].attrs["lo_l_tilt"][3:6]
        m = f["/grainpress/model"].attrs["mass"]
        ke = 0.5 * m * np.sum(f["/particles/all/velocity/value"][0] ** 2)
        # md prints 7 significant digits (%.7g / %.8g): half a unit in the last is 5e-7 relative
        self.assertAlmostEqual(col["volume"] / (lx * ly * lz), 1, delta=5e-8)
        self.assertAlmostEqual(col["ke"] / ke, 1, delta=5e-7)


if __name__ == "__main__":
    unittest.main()
