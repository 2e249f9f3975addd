-- grainpress results database (SQLite 3.31 or later: generated columns).
--
-- One file per campaign directory, opened in WAL mode so that `grainpress
-- status` and `sqlite3` can read while a run writes. Applied on every open;
-- every statement is idempotent (IF NOT EXISTS; the views are dropped
-- and created again). The C++ side embeds this
-- file at build time (campaign/store/results_schema.cpp.in); all SQL that
-- reads or writes these tables lives in campaign/store/.
--
-- Units: d = 1 (particle diameter), m = 1, k = 1 (bond stiffness),
-- tau = sqrt(m/k). Pressures and moduli in k/d; times in tau; strains
-- dimensionless. Timestamps are ISO 8601 UTC text ('2026-01-31T12:00:00.000Z').
-- A real column that was not measured is NULL (a NaN bound from C++ is
-- stored as NULL by SQLite).
--
-- E_eff = 3 K (1 - 2 nu) / (2 - 2 nu^2) with the bulk solid's K = 1.24 k/d and
-- nu = 1/4 (the paper's normalisation) = 0.992 k/d. It appears in the view
-- paper_constants and, because a generated column cannot read a table, once
-- more in timeseries.p_over_eeff and measurements.p_over_eeff.

PRAGMA user_version = 5;  -- schema version; raise it when a table changes
-- 2: timeseries.phi_err and phi_points; the analysis table (tools/analyse).
--    A database of version 1 gets the two columns by ALTER TABLE ADD COLUMN
--    when opened read-write (campaign/store/store.cpp, Store::open): a
--    CREATE TABLE IF NOT EXISTS never changes a table that exists.
-- 3: jobs.program_version; the artifacts table (every file a run wrote).
--    An older database gets the column the same way and the table from
--    its CREATE TABLE IF NOT EXISTS.
-- 4: jobs.canonical (the canonical string, until 3 in params as
--    "canonical") and jobs.params as nested JSON. An older database gets the
--    column the same way and each job's params rewritten from its canonical
--    string (campaign/store/store.cpp, move_canonical_out).
-- 5: timeseries.rate (the adaptive rate schedule); an older database gets
--    the column the same way (campaign/store/store.cpp, migrate_to_5).

-- The paper's normalising constants, one row.
CREATE VIEW IF NOT EXISTS paper_constants AS
SELECT 1.24 AS K,                                             -- bulk modulus of the solid, k/d
       0.25 AS nu,                                            -- Poisson ratio of the solid
       3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25) AS E_eff;  -- k/d

CREATE TABLE IF NOT EXISTS campaigns (
  id        INTEGER PRIMARY KEY,              -- row id
  name      TEXT NOT NULL UNIQUE,             -- campaign name from the YAML file
  file      TEXT NOT NULL,                    -- path of the campaign file as given
  spec      TEXT NOT NULL,                    -- full text of the campaign file at the last submit
  created   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),  -- first submit
  updated   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))   -- last submit
);

-- A job is identified by the hash of its canonical parameters, so a job that
-- two campaigns (or two submits) share is one row.
CREATE TABLE IF NOT EXISTS jobs (
  id            TEXT PRIMARY KEY,             -- hash of the canonical parameters
  campaign_id   INTEGER NOT NULL REFERENCES campaigns(id),  -- campaign that first planned it
  kind          TEXT NOT NULL CHECK (kind IN ('build', 'compact', 'measure')),
  parent_id     TEXT REFERENCES jobs(id) DEFERRABLE INITIALLY DEFERRED,  -- job whose output it starts from
  -- The parameters as JSON, nested as the canonical string is
  -- (campaign/store/params_json.hpp): json_extract(params, '$.protocol.dt'),
  -- '$.model.eps_p', '$.scene.kind'; infinities are 1e999 and -1e999, a
  -- parameter not used null. Beside them "variant" (the position of the job's
  -- variant in its campaign's list, as first planned) and for a measurement
  -- "target_phi" and "parent" (the id of its compaction).
  params        TEXT NOT NULL,
  eps_p         REAL,                         -- plastic yield strain (dimensionless), NULL for build jobs
  seed          INTEGER,                      -- scene seed / replica
  status        TEXT NOT NULL DEFAULT 'pending'  -- a job no campaign_jobs row links is retired (see the views)
                CHECK (status IN ('pending', 'running', 'interrupted', 'done', 'failed', 'waiting')),
  attempts      INTEGER NOT NULL DEFAULT 0,   -- times the job was started
  error         TEXT,                         -- last error message, NULL if none
  host          TEXT,                         -- host name of the last attempt
  rank          INTEGER,                      -- MPI rank of the last attempt
  started       TEXT,                         -- start of the last attempt
  finished      TEXT,                         -- end of the last attempt
  wall_seconds  REAL NOT NULL DEFAULT 0,      -- wall time summed over attempts, s
  particle_steps INTEGER NOT NULL DEFAULT 0,  -- particles x steps computed, summed over attempts
  branched_from TEXT REFERENCES jobs(id) DEFERRABLE INITIALLY DEFERRED,  -- issue 7: job whose checkpoint it started from
  branch_step   INTEGER,                      -- step of that checkpoint
  created       TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  -- Schema 3, last (see timeseries.phi_err): the build that ran the job's
  -- last attempt, gp::version_string() ("0.1 (git 445d273)", the string of
  -- `grainpress --version`), set when it starts and again when it ends.
  program_version TEXT,
  -- Schema 4, last: the canonical parameter string, what the id hashes
  -- (campaign/spec/canonical.cpp; not JSON: a format tag, then the fields in
  -- a fixed order, numbers as %.17g). Until schema 3 it was params' "canonical".
  canonical     TEXT NOT NULL DEFAULT ''
);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs(status);
CREATE INDEX IF NOT EXISTS jobs_by_campaign ON jobs(campaign_id);

-- Every campaign a job belongs to (a job shared between campaigns appears once per campaign).
CREATE TABLE IF NOT EXISTS campaign_jobs (
  campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
  job_id      TEXT NOT NULL REFERENCES jobs(id),
  PRIMARY KEY (campaign_id, job_id)
) WITHOUT ROWID;
-- Whether a job is in some plan (the views ask for every row they show).
CREATE INDEX IF NOT EXISTS campaign_jobs_by_job ON campaign_jobs(job_id);

-- The compaction trajectory, one row per sampled step.
CREATE TABLE IF NOT EXISTS timeseries (
  job_id      TEXT NOT NULL REFERENCES jobs(id),
  step        INTEGER NOT NULL,               -- integrator step
  time        REAL NOT NULL,                  -- tau
  strain      REAL NOT NULL,                  -- per-edge true strain eps (volumetric 3 eps)
  phi         REAL,                           -- packing fraction, NULL where not measured
  pressure    REAL NOT NULL,                  -- P = (sum m v v + virial)/(3V), k/d
  p_over_eeff REAL GENERATED ALWAYS AS (pressure / (3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25))) VIRTUAL,  -- P/E_eff
  pxx REAL NOT NULL, pyy REAL NOT NULL, pzz REAL NOT NULL,  -- pressure tensor, k/d
  pxy REAL NOT NULL, pxz REAL NOT NULL, pyz REAL NOT NULL,  -- k/d
  e_kinetic   REAL NOT NULL,                  -- total kinetic energy, k d^2
  e_bond      REAL NOT NULL,                  -- total bond energy, k d^2
  e_contact   REAL NOT NULL,                  -- total contact energy, k d^2
  contacts    INTEGER NOT NULL,               -- number of touching non-bonded pairs
  frac_plastic REAL NOT NULL,                 -- fraction of bonds plastically activated
  max_strain  REAL NOT NULL,                  -- largest |bond strain| (r - r0)/r0 at this step
  shared_from TEXT REFERENCES jobs(id),       -- issue 7: NULL, or the job this row was copied from
  -- Schema 2, last so that a version-1 database given them by ALTER TABLE
  -- ADD COLUMN has the same columns in the same order:
  phi_err     REAL,                           -- standard error of phi, NULL where not known
  phi_points  INTEGER,                        -- Monte Carlo points behind phi, NULL where not known
  -- Schema 5, last for the same reason:
  rate        REAL,                           -- per-edge true strain rate of the step after the row, 1/tau; NULL where not known
  PRIMARY KEY (job_id, step)
) WITHOUT ROWID;

-- Measurements on a copy of the state at a target packing fraction.
CREATE TABLE IF NOT EXISTS measurements (
  job_id       TEXT NOT NULL REFERENCES jobs(id),
  target_phi   REAL NOT NULL,                 -- requested packing fraction
  step         INTEGER,                       -- step of the compaction at which it was taken
  strain       REAL,                          -- per-edge true strain there
  phi          REAL,                          -- measured packing fraction (Monte Carlo)
  phi_err      REAL,                          -- its standard error
  phi_points   INTEGER,                       -- Monte Carlo points used
  pressure     REAL,                          -- k/d
  p_over_eeff  REAL GENERATED ALWAYS AS (pressure / (3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25))) VIRTUAL,
  K_P          REAL, K_P_err REAL,            -- bulk modulus of the packing, k/d, and fit error
  G_P          REAL, G_P_err REAL,            -- shear modulus, k/d, and fit error
  nu_P         REAL, nu_P_err REAL,           -- Poisson ratio and its error
  frac_plastic REAL,                          -- fraction of bonds plastically activated
  mean_strain  REAL,                          -- mean bond strain (r - r0)/r0
  rms_strain   REAL,                          -- rms bond strain
  max_strain   REAL,                          -- largest |bond strain|
  created      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  PRIMARY KEY (job_id, target_phi)
) WITHOUT ROWID;

-- Bond-strain histograms at a target: bonds in compression, tension, or the
-- linear (signed) distribution. Bins [bin_lo, bin_hi) of strain.
CREATE TABLE IF NOT EXISTS histograms (
  job_id     TEXT NOT NULL REFERENCES jobs(id),
  target_phi REAL NOT NULL,
  kind       TEXT NOT NULL CHECK (kind IN ('compression', 'tension', 'linear')),
  bin_lo     REAL NOT NULL,                   -- lower bin edge, strain
  bin_hi     REAL NOT NULL,                   -- upper bin edge, strain
  count      INTEGER NOT NULL,                -- bonds in the bin
  PRIMARY KEY (job_id, target_phi, kind, bin_lo)
) WITHOUT ROWID;

-- Checkpoint files written for a job (the files themselves are the truth;
-- this is the index the planner uses to find branch points).
CREATE TABLE IF NOT EXISTS checkpoints (
  job_id     TEXT NOT NULL REFERENCES jobs(id),
  step       INTEGER NOT NULL,                -- step of the saved state
  time       REAL,                            -- tau
  strain     REAL,                            -- per-edge true strain
  max_strain REAL,                            -- issue 7: running max of |bond strain| over the history
  path       TEXT NOT NULL,                   -- file path
  checksum_ok INTEGER NOT NULL DEFAULT 1 CHECK (checksum_ok IN (0, 1)),  -- 0 once a read found it damaged
  created    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  PRIMARY KEY (job_id, step)
) WITHOUT ROWID;

-- Every file a run wrote and keeps (schema 3): what tools/plot and
-- `grainpress export` look files up in, so they find them wherever the
-- database is. A file written again (a scene rebuilt, a target state
-- recomputed) replaces its row; a checkpoint pruned loses it. The file is
-- the truth: size and checksum tell whether it is still the one written.
CREATE TABLE IF NOT EXISTS artifacts (
  path       TEXT NOT NULL,                   -- relative to the database's directory when the file is below it, else absolute
  kind       TEXT NOT NULL CHECK (kind IN ('scene', 'checkpoint', 'target', 'snapshot', 'branch', 'ladder')),
  job_id     TEXT NOT NULL,                   -- the job the file belongs to (whose id names it): a scene its build,
                                              -- a target state or snapshot its compaction, a ladder state its trunk
  target_phi REAL,                            -- target and snapshot: the target packing fraction; else NULL
  step       INTEGER,                         -- step of the saved state, NULL where not known (a LAMMPS dump says it inside)
  size       INTEGER NOT NULL,                -- bytes
  checksum   TEXT NOT NULL,                   -- 'fnv1a64:' and 16 hex digits: FNV-1a (64 bit) of the whole file
  program_version TEXT NOT NULL,              -- gp::version_string() of the build that recorded it
  created    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  PRIMARY KEY (path)
) WITHOUT ROWID;  -- one b-tree, no index by job: a campaign's few hundred rows are read whole

-- What happened, for people: warnings (a damaged checkpoint skipped), errors, progress.
CREATE TABLE IF NOT EXISTS events (
  id      INTEGER PRIMARY KEY,
  time    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  job_id  TEXT,                               -- NULL for campaign-wide events (no foreign key: logs outlive jobs)
  level   TEXT NOT NULL CHECK (level IN ('debug', 'info', 'warn', 'error')),
  message TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS events_by_job ON events(job_id);

-- The paper's numbers as tools/analyse fits them (definitions: tools/PLOTS.md,
-- "Analysis"); a run of tools/analyse replaces its campaign's rows. The
-- statement between the two marker lines is, character for character, the
-- one tools/grainpress_analysis/analysis.py runs (ANALYSIS_SCHEMA), so a
-- database made by either has the same table; tests/test_plan_cost.cpp
-- checks that they agree.
-- analysis table: begin
CREATE TABLE IF NOT EXISTS analysis (
  campaign    TEXT NOT NULL,     -- campaign name, or '*' for every job in the database
  quantity    TEXT NOT NULL,     -- phi_c, phi_star, beta_onset, beta_pressure, beta_frac_plastic, decay_slope
  eps_p       REAL,              -- yield strain the row is about; NULL for quantities of the whole study
  value       REAL,              -- the number (dimensionless)
  uncertainty REAL,              -- its uncertainty, see method
  range_lo    REAL,              -- range it was fitted on (phi - phi_c, phi, or u; see method)
  range_hi    REAL,
  residual    REAL,              -- rms residual of the fit (log10 units for collapses and slopes)
  n_points    INTEGER,           -- data points used
  paper_value REAL,              -- the paper's value, NULL if it gives none
  method      TEXT NOT NULL,     -- how value, uncertainty and range were obtained
  created     TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
-- analysis table: end

-- ---------------------------------------------------------------------------
-- The paper's curves.
--
-- Only the jobs of a current plan (issue 25): a job is in a campaign's plan
-- while campaign_jobs links them; `grainpress run --replace-plan` unlinks the
-- jobs an edited campaign no longer plans, and a job no campaign links is
-- retired: its rows stay in the tables but no view shows them. A measurement
-- row keyed by its compaction's id and target hides when every measurement
-- job of that compaction and target is retired (a target taken out of the list). The views are dropped
-- and created again on every read-write open, so an older database gets
-- today's definitions.

-- Figure numbers are the paper's, as tools/plot names its files
-- (tools/PLOTS.md); tools/plot leaves bulk-solid jobs out of every figure
-- but Fig. 10 (tools/grainpress_analysis/queries.py). Fig. 2 (the packing
-- rendered) reads LAMMPS dumps, Figs. 7 and 8 the histograms table and
-- Fig. 11 the measurements table directly: no view of their own.

-- Figs. 3 and 6: pressure against packing fraction, normalised by E_eff, per
-- eps_p and seed (Fig. 3: P/E_eff; Fig. 6: P over the elastic curve's P).
-- tools/analyse fits phi_c, phi* and beta_pressure on it.
DROP VIEW IF EXISTS pressure_vs_phi;
CREATE VIEW pressure_vs_phi AS
SELECT j.campaign_id, j.id AS job_id, j.eps_p, j.seed, t.step, t.phi,
       t.pressure,                                 -- k/d
       t.pressure / c.E_eff AS p_over_eeff         -- dimensionless
FROM timeseries t JOIN jobs j ON j.id = t.job_id CROSS JOIN paper_constants c
WHERE j.kind = 'compact' AND t.phi IS NOT NULL
  AND EXISTS (SELECT 1 FROM campaign_jobs cj WHERE cj.job_id = j.id);

-- Fig. 5: moduli of the packing against phi; K_P and G_P also normalised by E_eff.
DROP VIEW IF EXISTS moduli_vs_phi;
CREATE VIEW moduli_vs_phi AS
SELECT j.campaign_id, m.job_id, j.eps_p, j.seed, m.target_phi, m.phi, m.phi_err,
       m.K_P, m.K_P_err, m.G_P, m.G_P_err, m.nu_P, m.nu_P_err,
       m.K_P / c.E_eff AS K_P_over_eeff, m.G_P / c.E_eff AS G_P_over_eeff
FROM measurements m JOIN jobs j ON j.id = m.job_id CROSS JOIN paper_constants c
WHERE EXISTS (SELECT 1 FROM campaign_jobs cj WHERE cj.job_id = j.id)
  AND (NOT EXISTS (SELECT 1 FROM jobs mj
                   WHERE mj.kind = 'measure' AND mj.parent_id = m.job_id
                     AND json_extract(mj.params, '$.target_phi') = m.target_phi)
       OR EXISTS (SELECT 1 FROM jobs mj JOIN campaign_jobs cj ON cj.job_id = mj.id
                  WHERE mj.kind = 'measure' AND mj.parent_id = m.job_id
                    AND json_extract(mj.params, '$.target_phi') = m.target_phi));

-- Fig. 9: fraction of plastically activated bonds against phi (tools/analyse: beta_frac_plastic).
DROP VIEW IF EXISTS frac_plastic_vs_phi;
CREATE VIEW frac_plastic_vs_phi AS
SELECT j.campaign_id, j.id AS job_id, j.eps_p, j.seed, t.step, t.phi, t.frac_plastic
FROM timeseries t JOIN jobs j ON j.id = t.job_id
WHERE j.kind = 'compact' AND t.phi IS NOT NULL
  AND EXISTS (SELECT 1 FROM campaign_jobs cj WHERE cj.job_id = j.id);

-- Fig. 10 (appendix): bulk solid, P/K against the true volumetric strain 3 eps.
DROP VIEW IF EXISTS bulk_pressure_vs_strain;
CREATE VIEW bulk_pressure_vs_strain AS
SELECT j.campaign_id, j.id AS job_id, j.eps_p, j.seed, t.step,
       3.0 * t.strain AS volumetric_strain,        -- true volumetric strain
       t.pressure / c.K AS p_over_k                 -- dimensionless
FROM timeseries t JOIN jobs j ON j.id = t.job_id CROSS JOIN paper_constants c
WHERE j.kind = 'compact'
  AND EXISTS (SELECT 1 FROM campaign_jobs cj WHERE cj.job_id = j.id);
