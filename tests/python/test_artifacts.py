"""tools/plot finds snapshot files through the artifacts table of the results
database (schemas/results.sql, schema 3), wherever the database is: paths
relative to the database's directory or absolute; the table comes before the
older lookups; a file whose size is not the recorded one is not drawn. The
checksum the table records is FNV-1a 64 (campaign/store/store.hpp)."""
import os
import sqlite3
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(HERE, "..", "..", "tools")
sys.path.insert(0, HERE)
sys.path.insert(0, TOOLS)

import synthetic_db  # noqa: E402
from grainpress_analysis import queries  # noqa: E402


def plot(*args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, "plot"), *args], capture_output=True, text=True,
                          timeout=300)


def record(db, path, job="compact-0.05", target=0.7):
    con = sqlite3.connect(db)
    con.execute("INSERT INTO artifacts (path, kind, job_id, target_phi, step, size, checksum, program_version) "
                "VALUES (?, 'snapshot', ?, ?, 100, ?, ?, 'test')",
                (path, job, target, os.path.getsize(path if os.path.isabs(path) else
                                                    os.path.join(os.path.dirname(db), path)), "fnv1a64:0"))
    con.commit()
    con.close()


class SnapshotsThroughArtifacts(unittest.TestCase):
    def test_fnv1a64_matches_the_published_test_vectors(self):
        # FNV-1a 64 of "" and "a" (the offset basis, and Landon Curt Noll's test vector).
        with tempfile.TemporaryDirectory() as tmp:
            for text, want in ((b"", "fnv1a64:cbf29ce484222325"), (b"a", "fnv1a64:af63dc4c8601ec8c")):
                p = os.path.join(tmp, "f")
                with open(p, "wb") as f:
                    f.write(text)
                self.assertEqual(queries.file_checksum(p), want)

    def test_a_snapshot_recorded_outside_the_database_directory_is_found_and_drawn(self):
        with tempfile.TemporaryDirectory() as tmp:
            os.makedirs(os.path.join(tmp, "db"))
            os.makedirs(os.path.join(tmp, "work", "snapshots"))
            db = synthetic_db.build(os.path.join(tmp, "db", "r.sqlite"), with_bulk=False, with_snapshot=False)
            dump = os.path.join(tmp, "work", "snapshots", "compact-0.05.phi0.7.dump")
            synthetic_db.write_dump(dump, np.random.default_rng(2), grains=2)
            record(db, dump)
            con = queries.connect(db)
            self.assertEqual(queries.snapshot_paths(con, db), [(0.05, 0.7, dump)])
            con.close()
            r = plot(db, os.path.join(tmp, "figs"), "--only", "fig02", "--dpi", "40")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertNotIn("skipped fig02", r.stderr)
            self.assertTrue(os.path.isfile(os.path.join(tmp, "figs", "fig02_packing.png")))

    def test_a_relative_path_resolves_against_the_database_directory_and_wins_over_the_layout(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = synthetic_db.build(os.path.join(tmp, "r.sqlite"), with_bulk=False, with_snapshot=False)
            os.makedirs(os.path.join(tmp, "snapshots"))
            os.makedirs(os.path.join(tmp, "kept"))
            # one in the runner's layout, which the older lookup would find ...
            synthetic_db.write_dump(os.path.join(tmp, "snapshots", "compact-0.05.phi0.7.dump"),
                                    np.random.default_rng(2), grains=2)
            # ... and the one the table names
            synthetic_db.write_dump(os.path.join(tmp, "kept", "s.dump"), np.random.default_rng(3), grains=2)
            record(db, os.path.join("kept", "s.dump"))
            con = queries.connect(db)
            self.assertEqual(queries.snapshot_paths(con, db), [(0.05, 0.7, os.path.join(tmp, "kept", "s.dump"))])
            con.close()

    def test_a_snapshot_of_another_size_than_recorded_is_skipped_with_the_reason(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = synthetic_db.build(os.path.join(tmp, "r.sqlite"), with_bulk=False, with_snapshot=False)
            dump = os.path.join(tmp, "s.dump")
            synthetic_db.write_dump(dump, np.random.default_rng(2), grains=2)
            record(db, dump)
            with open(dump, "a") as f:
                f.write("\n")
            r = plot(db, os.path.join(tmp, "figs"), "--only", "fig02", "--dpi", "40")
            self.assertIn("skipped fig02", r.stderr)
            self.assertIn("not the file the run wrote", r.stderr)
            self.assertFalse(os.path.isfile(os.path.join(tmp, "figs", "fig02_packing.png")))


if __name__ == "__main__":
    unittest.main()
