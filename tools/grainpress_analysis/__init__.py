"""grainpress_analysis: the fits and figures of the paper, read from a results database.

Modules:
  queries  -- every SQL statement the tools run (the database is the only input)
  fits     -- phi_c, P/P_elastic, phi*(eps_p), the collapse exponent beta, the decay slope
  analysis -- runs the fits on a database and writes the `analysis` table
  dump     -- reads a LAMMPS text dump (the snapshots behind Fig. 2)
  render   -- draws a packing as depth-sorted discs (Fig. 2)
  figures  -- one function per figure of the paper

Units: d = 1, m = 1, k = 1, tau = sqrt(m/k); pressures and moduli in k/d,
strains and packing fractions dimensionless.
"""

PAPER_PHI_C = 0.5992      # the paper's packing fraction at jamming
PAPER_BETA = 1.3          # the paper's collapse exponent, "about 1.3"
PAPER_DECAY_SLOPE = -0.5  # the paper's decay of P/P_elastic after onset, "about -1/2"
E_EFF = 3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25)  # k/d, as in schemas/results.sql
K_SOLID = 1.24            # k/d, bulk modulus of the solid
