"""The LAMMPS dump reader (Fig. 2's input): columns by name, last frame, located errors."""
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))

from grainpress_analysis.dump import DumpError, read_last_frame  # noqa: E402

FRAME = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp pp pp
0 10
0 10
0 10
ITEM: ATOMS id type mol x y z ix iy iz vx vy vz fx fy fz excess
1 1 1 1.5 2 3 0 0 0 0 0 0 0 0 0 0.1
2 1 2 4 5 6 0 0 0 0 0 0 0 0 0 {ex}
"""


class Dump(unittest.TestCase):
    def write(self, text):
        f = tempfile.NamedTemporaryFile("w", suffix=".dump", delete=False)
        f.write(text)
        f.close()
        self.addCleanup(os.unlink, f.name)
        return f.name

    def test_last_frame_and_named_columns(self):
        p = self.write(FRAME.format(step=0, ex=0.0) + FRAME.format(step=500, ex=0.25))
        fr = read_last_frame(p)
        self.assertEqual(fr.step, 500)
        self.assertEqual(len(fr), 2)
        self.assertEqual(list(fr.columns["excess"]), [0.1, 0.25])
        self.assertEqual(list(fr.columns["x"]), [1.5, 4.0])
        self.assertEqual(list(fr.hi), [10, 10, 10])

    def test_truncated_file_names_the_line(self):
        p = self.write("\n".join(FRAME.format(step=0, ex=0).splitlines()[:-1]) + "\n")
        with self.assertRaises(DumpError) as e:
            read_last_frame(p)
        self.assertIn(p + ":", str(e.exception))
        self.assertIn("1 of 2 atoms", str(e.exception))

    def test_bad_number_names_its_line(self):
        p = self.write(FRAME.format(step=0, ex="zero"))
        with self.assertRaises(DumpError) as e:
            read_last_frame(p)
        self.assertIn(f"{p}:11:", str(e.exception))

    def test_not_a_dump(self):
        p = self.write("hello\n")
        with self.assertRaises(DumpError) as e:
            read_last_frame(p)
        self.assertIn(f"{p}:1:", str(e.exception))


if __name__ == "__main__":
    unittest.main()
