//! Fitting the τ models (eq. 8, 9) to bench measurements, τ = F_IAE / F_OAE
//! (eq. 7): `arslrm fit-tau`.
//!
//! **Input** (CSV, header row required, names case-insensitive, `#` lines
//! are comments, other columns ignored): `distance` \[m\] from the rotor
//! centre to the surface, `thrust` (any force unit), and the free-air thrust
//! at the same command, given either per row in `free_thrust` (same unit) or
//! by *free-air rows*: rows with an empty or `inf` distance, whose `thrust`
//! is the reference of the rows with the same `command` cell (all rows when
//! there is no `command` column; several reference rows are averaged). A
//! non-empty `free_thrust` cell takes precedence. Optional `radius` \[m\] per
//! row, else the caller's default. τ_i = thrust_i / free_i; a row with
//! τ_i ≤ 1 is refused, since neither model gives it at any distance.
//!
//! **Models**: ground `τ = 1/(1 - c (R/4z)²)` (eq. 8 with its `1/16`
//! scaled by `c`: the factor [`crate::uncertainty`]'s `ground_scale`
//! applies, nominal 1); ceiling eq. (9) in `(k1, k2)`, `k2` in metres here.
//! Least squares on τ with relative residuals `(τ_i - τ(z_i))/τ_i`, since a
//! bench's thrust noise is a fraction of the reading (with constant noise
//! instead the intervals err on the wide side), by Levenberg-Marquardt from
//! the linearisation `R (1-1/τ)^(-1/2) = √k1 (z + k2)` (ground:
//! `1 - 1/τ = c (R/4z)²`). 95 % intervals from `σ² (JᵀWJ)⁻¹`,
//! `W = diag(τ_i⁻²)`, with Student's t ([`t975`]), and optionally from a
//! seeded pairs bootstrap (percentiles).
//!
//! **`tau_rel`**: `[uncertainty] tau_rel` draws each coefficient (`k1`,
//! `k2`, `c`) independently from `nominal · [1 - r, 1 + r]`. The fit's
//! figure is the smallest `r` whose extreme worlds (every coefficient at the
//! end that raises τ, resp. lowers it) span the 95 % confidence band of τ at
//! every measured distance: the spread that lets the flown τ be as far off
//! as the data allow, and no further. It is taken around the values the
//! scenario flies: the fitted `k1`, `k2` (the snippet sets them) and, for the
//! ground, the nominal `c = 1` (the scenario format has no key for `c`).
//! With a bootstrap the larger of its figure and the covariance one is
//! used. A shared free-air reference's error scales its rows' τ together;
//! that systematic part is not in the intervals.

use crate::error::num_p;
use crate::params::{AeroConfig, LengthUnit, UncertaintyConfig};
use std::collections::HashMap;

/// Which surface effect a data set measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Effect {
    /// Surface below, eq. (8): one coefficient `c`.
    Ground,
    /// Surface above, eq. (9): `k1`, `k2`.
    Ceiling,
}

impl Effect {
    fn params(self) -> usize {
        match self {
            Effect::Ground => 1,
            Effect::Ceiling => 2,
        }
    }
    fn eq(self) -> u8 {
        match self {
            Effect::Ground => 8,
            Effect::Ceiling => 9,
        }
    }
}

impl std::fmt::Display for Effect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Effect::Ground => "ground",
            Effect::Ceiling => "ceiling",
        })
    }
}

/// Why measurements could not be read or fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A bad header, row or cell.
    #[error("line {line}: {column}: {problem}")]
    Input {
        /// CSV line, 1-based (the header is line 1 unless comments precede it).
        line: u64,
        /// Column (`csv` for a malformed row).
        column: &'static str,
        /// What is wrong.
        problem: Problem,
    },
    /// Fewer measurement rows than parameters + 1.
    #[error("{rows} measurement row(s): the {effect} fit needs at least {needed}")]
    TooFewRows {
        /// Measurement rows read.
        rows: usize,
        /// Rows needed.
        needed: usize,
        /// The model.
        effect: Effect,
    },
    /// The fit found no minimum.
    #[error("the {effect} fit did not converge: {reason}")]
    NotConverged {
        /// The model.
        effect: Effect,
        /// Why.
        reason: String,
    },
    /// The fitted values are outside what a scenario accepts.
    #[error("the fit gives {field} outside what a scenario accepts: {message}")]
    Unusable {
        /// Dotted scenario field.
        field: String,
        /// The scenario check's message.
        message: String,
    },
}

/// What is wrong with a cell or row of the measurements.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// Malformed CSV (e.g. more cells than the header), the reader's message.
    #[error("{0}")]
    Csv(String),
    /// A required column is not in the header (given here).
    #[error("no such column (header: {0})")]
    MissingColumn(String),
    /// Neither a `free_thrust` column nor a free-air row; the header.
    #[error("no such column (header: {0}), and no free-air row (empty or inf distance)")]
    NoFreeAir(String),
    /// A required cell is empty.
    #[error("empty")]
    Empty,
    /// Not a number (the cell's text).
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// NaN.
    #[error("NaN")]
    NaN,
    /// A distance, thrust or radius that is not a finite number > 0.
    #[error("must be a finite number > 0, got {0}")]
    NotPositive(f64),
    /// No `free_thrust` cell and no free-air row for the row's command (given).
    #[error("empty, and no free-air row (empty or inf distance) for command `{0}`")]
    NoReference(String),
    /// τ = thrust / free thrust ≤ 1, which eq. (8)/(9) gives at no distance.
    #[error("thrust / free thrust = {0}: tau <= 1, which the model gives at no distance (a far row within the bench's noise of free air: leave it out or re-measure the free-air thrust)")]
    TauNotAboveOne(f64),
}

fn input(line: u64, column: &'static str, problem: Problem) -> FitError {
    FitError::Input {
        line,
        column,
        problem,
    }
}

/// One measurement: distance `z_m`, rotor radius `r_m`, and `tau` (eq. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// CSV line.
    pub line: u64,
    /// Rotor centre to surface \[m\].
    pub z_m: f64,
    /// Rotor radius \[m\].
    pub r_m: f64,
    /// Measured thrust / free-air thrust.
    pub tau: f64,
}

/// Bench measurements read from CSV (see the module docs for the format).
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    /// The rows with a distance.
    pub rows: Vec<Row>,
    /// How many free-air reference rows were read.
    pub reference_rows: usize,
}

/// `text` as a number (`None` if empty); NaN is an error.
fn cell(text: &str, line: u64, column: &'static str) -> Result<Option<f64>, FitError> {
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_nan() => Err(input(line, column, Problem::NaN)),
        Ok(v) => Ok(Some(v)),
        Err(_) => Err(input(line, column, Problem::NotANumber(text.into()))),
    }
}

fn positive(v: f64, line: u64, column: &'static str) -> Result<f64, FitError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(input(line, column, Problem::NotPositive(v)))
    }
}

impl Measurements {
    /// Reads a CSV file (at most 16 MiB).
    pub fn load(path: &std::path::Path, radius_m: f64) -> Result<Self, FitError> {
        let text = crate::error::read_text(path, 16 << 20).map_err(|message| FitError::Io {
            path: path.display().to_string(),
            message,
        })?;
        Self::parse(&text, radius_m)
    }

    /// Parses CSV text; `radius_m` is the rotor radius \[m\] of rows without a `radius` cell.
    pub fn parse(text: &str, radius_m: f64) -> Result<Self, FitError> {
        let csv_err = |e: csv::Error| {
            let line = e.position().map_or(1, |p| p.line());
            input(line, "csv", Problem::Csv(e.to_string()))
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header = rdr.headers().map_err(csv_err)?.clone();
        let line1 = header.position().map_or(1, |p| p.line());
        let names = header.iter().collect::<Vec<_>>().join(",");
        let col = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
        let need = |c| col(c).ok_or_else(|| input(line1, c, Problem::MissingColumn(names.clone())));
        let (i_z, i_t) = (need("distance")?, need("thrust")?);
        let (i_free, i_r, i_cmd) = (col("free_thrust"), col("radius"), col("command"));
        // (line, command, distance, thrust, free_thrust, radius) of the rows with a distance.
        let mut raw = Vec::new();
        let mut refs: HashMap<String, (f64, usize)> = HashMap::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(0, |p| p.line());
            let get = |i: Option<usize>| i.and_then(|i| rec.get(i)).unwrap_or("");
            let command = get(i_cmd).to_string();
            let z = cell(get(Some(i_z)), line, "distance")?;
            let t = cell(get(Some(i_t)), line, "thrust")?;
            let t = positive(
                t.ok_or(input(line, "thrust", Problem::Empty))?,
                line,
                "thrust",
            )?;
            match z {
                None | Some(f64::INFINITY) => {
                    let e = refs.entry(command).or_default();
                    (e.0, e.1) = (e.0 + t, e.1 + 1);
                }
                Some(z) => {
                    let free = cell(get(i_free), line, "free_thrust")?;
                    let free = free.map(|f| positive(f, line, "free_thrust")).transpose()?;
                    let r = cell(get(i_r), line, "radius")?.unwrap_or(radius_m);
                    let (z, r) = (positive(z, line, "distance")?, positive(r, line, "radius")?);
                    raw.push((line, command, z, t, free, r));
                }
            }
        }
        if i_free.is_none() && refs.is_empty() {
            return Err(input(line1, "free_thrust", Problem::NoFreeAir(names)));
        }
        let mut rows = Vec::with_capacity(raw.len());
        for (line, command, z_m, t, free, r_m) in raw {
            let free = match (free, refs.get(&command)) {
                (Some(f), _) => f,
                (None, Some(&(sum, k))) => sum / k as f64,
                (None, None) => {
                    return Err(input(line, "free_thrust", Problem::NoReference(command)))
                }
            };
            let tau = t / free;
            if tau <= 1.0 {
                return Err(input(line, "thrust", Problem::TauNotAboveOne(tau)));
            }
            rows.push(Row {
                line,
                z_m,
                r_m,
                tau,
            });
        }
        let reference_rows = refs.values().map(|v| v.1).sum();
        Ok(Self {
            rows,
            reference_rows,
        })
    }
}

/// τ and `∂τ/∂θ` of the fitted model (θ = `[c, _]` or `[k1, k2_m]`) for `row`;
/// `None` outside the model's domain (at or past its singular distance).
fn eval(effect: Effect, th: [f64; 2], row: &Row) -> Option<(f64, [f64; 2])> {
    let (z, r) = (row.z_m, row.r_m);
    match effect {
        Effect::Ground => {
            let x2 = (r / (4.0 * z)).powi(2);
            let tau = 1.0 / (1.0 - th[0] * x2);
            (tau > 0.0 && tau.is_finite()).then_some((tau, [tau * tau * x2, 0.0]))
        }
        Effect::Ceiling => {
            let s = z + th[1];
            let u = r * r / (th[0] * s * s);
            let tau = 1.0 / (1.0 - u);
            (th[0] > 0.0 && s > 0.0 && u < 1.0)
                .then_some((tau, [-tau * tau * u / th[0], -2.0 * tau * tau * u / s]))
        }
    }
}

/// Sum of squared relative residuals `S`, `JᵀWJ` and `JᵀWr` (a 1-parameter fit gets
/// `a[1][1] = 1` so that the same 2×2 solve serves); `None` outside the domain.
fn normal(effect: Effect, th: [f64; 2], rows: &[Row]) -> Option<(f64, [[f64; 2]; 2], [f64; 2])> {
    let (mut s, mut a, mut g) = (0.0, [[0.0; 2]; 2], [0.0; 2]);
    for row in rows {
        let (tau, j) = eval(effect, th, row)?;
        let (res, j) = ((row.tau - tau) / row.tau, j.map(|x| x / row.tau));
        s += res * res;
        for i in 0..2 {
            g[i] += j[i] * res;
            for k in 0..2 {
                a[i][k] += j[i] * j[k];
            }
        }
    }
    if effect.params() == 1 {
        a[1][1] = 1.0;
    }
    Some((s, a, g))
}

/// Inverse of a symmetric 2×2 matrix; `None` if (relatively) singular.
fn inverse(a: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (det > 1e-12 * a[0][0] * a[1][1]).then(|| {
        [
            [a[1][1] / det, -a[0][1] / det],
            [-a[1][0] / det, a[0][0] / det],
        ]
    })
}

/// A least-squares solution: `θ`, the residual sum `S` and `(JᵀWJ)⁻¹`.
type Solution = ([f64; 2], f64, [[f64; 2]; 2]);

/// Levenberg-Marquardt from `th`, stopping when the Gauss-Newton step is
/// below 1e-10 of the parameters or lowers `S` by less than 1e-13 of it.
fn least_squares(effect: Effect, mut th: [f64; 2], rows: &[Row]) -> Result<Solution, String> {
    let (mut s, mut a, mut g) =
        normal(effect, th, rows).ok_or("the start lies outside the model's domain")?;
    let mut lambda = 1e-3;
    let mul = |m: [[f64; 2]; 2], g: [f64; 2]| {
        [
            m[0][0] * g[0] + m[0][1] * g[1],
            m[1][0] * g[0] + m[1][1] * g[1],
        ]
    };
    for _ in 0..200 {
        let ai =
            inverse(a).ok_or("the distances do not determine the parameters (JᵀJ singular)")?;
        let gn = mul(ai, g);
        // Converged: a negligible step, or one whose predicted decrease of S
        // is below what S itself resolves.
        let small = (0..2).all(|i| gn[i].abs() <= 1e-10 * (th[i].abs() + 1e-9));
        if small || g[0] * gn[0] + g[1] * gn[1] <= 1e-13 * s {
            return Ok((th, s, ai));
        }
        let damped = [
            [a[0][0] * (1.0 + lambda), a[0][1]],
            [a[1][0], a[1][1] * (1.0 + lambda)],
        ];
        let d = mul(inverse(damped).unwrap_or(ai), g);
        let next = [th[0] + d[0], th[1] + d[1]];
        match normal(effect, next, rows) {
            Some((s2, a2, g2)) if s2 <= s => {
                (th, s, a, g) = (next, s2, a2, g2);
                lambda *= 0.1;
            }
            _ => lambda *= 10.0,
        }
    }
    Err("no convergence in 200 iterations".into())
}

/// The linearised start: ground `1 - 1/τ = c (R/4z)²` through the origin;
/// ceiling the line `R (1 - 1/τ)^(-1/2) = √k1 z + √k1 k2` (the paper's
/// coefficients if the line is unusable).
fn start(effect: Effect, rows: &[Row]) -> [f64; 2] {
    match effect {
        Effect::Ground => {
            let x2 = |r: &Row| (r.r_m / (4.0 * r.z_m)).powi(2);
            let sxy: f64 = rows.iter().map(|r| x2(r) * (1.0 - 1.0 / r.tau)).sum();
            let c = sxy / rows.iter().map(|r| x2(r) * x2(r)).sum::<f64>();
            let c_max = rows
                .iter()
                .map(|r| 1.0 / x2(r))
                .fold(f64::INFINITY, f64::min);
            [if c < c_max { c } else { 0.5 * c_max }, 0.0]
        }
        Effect::Ceiling => {
            let n = rows.len() as f64;
            let y = |r: &Row| r.r_m / (1.0 - 1.0 / r.tau).sqrt();
            let mz = rows.iter().map(|r| r.z_m).sum::<f64>() / n;
            let my = rows.iter().map(y).sum::<f64>() / n;
            let sxy: f64 = rows.iter().map(|r| (r.z_m - mz) * (y(r) - my)).sum();
            let b = sxy / rows.iter().map(|r| (r.z_m - mz).powi(2)).sum::<f64>();
            let th = [b * b, (my - b * mz) / b];
            if b > 0.0 && rows.iter().all(|r| eval(effect, th, r).is_some()) {
                th
            } else {
                let d = AeroConfig::default();
                [d.k1, d.k2_m()]
            }
        }
    }
}

/// Student's t 97.5 % quantile with `dof` degrees of freedom: tabulated (6
/// decimals) up to 7, above that the Cornish-Fisher expansion in `1/ν`
/// (Abramowitz & Stegun 26.7.5; error < 3e-5 at ν = 8, falling as ν⁻⁵).
pub fn t975(dof: usize) -> f64 {
    const EXACT: [f64; 7] = [
        12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624,
    ];
    if let Some(&t) = dof.checked_sub(1).and_then(|i| EXACT.get(i)) {
        return t;
    }
    let (z, n) = (1.959963984540054_f64, dof as f64);
    let p = |k: i32| z.powi(k);
    z + (p(3) + z) / (4.0 * n)
        + (5.0 * p(5) + 16.0 * p(3) + 3.0 * z) / (96.0 * n * n)
        + (3.0 * p(7) + 19.0 * p(5) + 17.0 * p(3) - 15.0 * z) / (384.0 * n.powi(3))
        + (79.0 * p(9) + 776.0 * p(7) + 1482.0 * p(5) - 1920.0 * p(3) - 945.0 * z)
            / (92160.0 * n.powi(4))
}

/// Largest `tau_rel` the scenario accepts.
const TAU_REL_MAX: f64 = 0.9;

/// The smallest `r` whose extreme worlds around `nominal` span `band` (per
/// row `[lo, hi]`); [`TAU_REL_MAX`] if even that does not.
fn spread(effect: Effect, nominal: [f64; 2], rows: &[Row], band: &[[f64; 2]]) -> f64 {
    // The direction of each coefficient that raises τ (∂τ/∂k1, ∂τ/∂k2 < 0, ∂τ/∂c > 0).
    let up = match effect {
        Effect::Ground => [1.0, 0.0],
        Effect::Ceiling => [-1.0, -nominal[1].signum()],
    };
    let world = |r: f64, dir: f64, row: &Row| {
        let th = [0, 1].map(|i| nominal[i] * (1.0 + dir * up[i] * r));
        eval(effect, th, row).map_or(f64::INFINITY, |e| e.0)
    };
    let covers = |r: f64| {
        rows.iter()
            .zip(band)
            .all(|(row, b)| world(r, 1.0, row) >= b[1] && world(r, -1.0, row) <= b[0])
    };
    if !covers(TAU_REL_MAX) {
        return TAU_REL_MAX;
    }
    let (mut lo, mut hi) = (0.0, TAU_REL_MAX);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        *(if covers(mid) { &mut hi } else { &mut lo }) = mid;
    }
    hi
}

/// One fitted coefficient (SI: `k2` in metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Least-squares value.
    pub value: f64,
    /// Standard error, `√(σ² (JᵀWJ)⁻¹)ᵢᵢ`.
    pub se: f64,
    /// 95 % interval, `value ± t(0.975, n - p) se`.
    pub ci: [f64; 2],
}

/// The pairs bootstrap: rows resampled with replacement and refitted.
#[derive(Clone, Debug, PartialEq)]
pub struct Bootstrap {
    /// Resamples drawn.
    pub resamples: usize,
    /// Resamples whose fit failed (e.g. one distance only), left out.
    pub failed: usize,
    /// Seed of the resampling (the MMIX LCG of the crate's tests).
    pub seed: u64,
    /// Percentile 95 % intervals, per coefficient.
    pub ci: Vec<[f64; 2]>,
    /// `tau_rel` from the percentile band of τ (see the module docs).
    pub tau_rel: f64,
}

/// A fit of eq. (8) or (9) to measurements.
#[derive(Clone, Debug, PartialEq)]
pub struct TauFit {
    /// Which model.
    pub effect: Effect,
    /// Measurement rows.
    pub n: usize,
    /// Free-air reference rows read.
    pub reference_rows: usize,
    /// Range of the distances \[m\].
    pub z_m: [f64; 2],
    /// Range of the rotor radii \[m\].
    pub r_m: [f64; 2],
    /// `[c]` or `[k1, k2]`.
    pub params: Vec<Estimate>,
    /// RMS of the relative residuals of τ, `√(S/n)`.
    pub rms: f64,
    /// The t quantile of the intervals.
    pub t: f64,
    /// `tau_rel` from the covariance band of τ (see the module docs).
    pub tau_rel: f64,
    /// The bootstrap, if asked for.
    pub bootstrap: Option<Bootstrap>,
}

/// Linear-interpolation quantile of `v` (sorted here).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let h = q * (v.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    v[i] + f * (v[(i + 1).min(v.len() - 1)] - v[i])
}

fn range(v: impl Iterator<Item = f64>) -> [f64; 2] {
    v.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
        [lo.min(x), hi.max(x)]
    })
}

/// Fits `effect` to `m`; with `bootstrap > 0` also that many resamples drawn with `seed`.
pub fn fit(
    m: &Measurements,
    effect: Effect,
    bootstrap: usize,
    seed: u64,
) -> Result<TauFit, FitError> {
    let (rows, p) = (&m.rows, effect.params());
    if rows.len() < p + 1 {
        return Err(FitError::TooFewRows {
            rows: rows.len(),
            needed: p + 1,
            effect,
        });
    }
    let failed = |reason: String| FitError::NotConverged { effect, reason };
    let (th, s, ai) = least_squares(effect, start(effect, rows), rows).map_err(failed)?;
    let (dof, t) = (rows.len() - p, t975(rows.len() - p));
    let var = s / dof as f64;
    let params = (0..p)
        .map(|i| {
            let se = (var * ai[i][i]).sqrt();
            Estimate {
                value: th[i],
                se,
                ci: [th[i] - t * se, th[i] + t * se],
            }
        })
        .collect();
    let band = rows.iter().map(|r| {
        let (tau, j) = eval(effect, th, r)?;
        let h = t
            * (var
                * (j[0] * j[0] * ai[0][0] + 2.0 * j[0] * j[1] * ai[0][1] + j[1] * j[1] * ai[1][1]))
                .sqrt();
        Some([tau - h, tau + h])
    });
    let band: Vec<_> = band
        .collect::<Option<_>>()
        .ok_or_else(|| failed("outside the domain".into()))?;
    let nominal = if effect == Effect::Ground {
        [1.0, 0.0]
    } else {
        th
    };
    let bootstrap = (bootstrap > 0)
        .then(|| resample(effect, th, rows, nominal, bootstrap, seed))
        .transpose()
        .map_err(failed)?;
    Ok(TauFit {
        effect,
        n: rows.len(),
        reference_rows: m.reference_rows,
        z_m: range(rows.iter().map(|r| r.z_m)),
        r_m: range(rows.iter().map(|r| r.r_m)),
        params,
        rms: (s / rows.len() as f64).sqrt(),
        t,
        tau_rel: spread(effect, nominal, rows, &band),
        bootstrap,
    })
}

/// The pairs bootstrap of the fit `th`: `n` resamples of the rows drawn with `seed`.
fn resample(
    effect: Effect,
    th: [f64; 2],
    rows: &[Row],
    nominal: [f64; 2],
    n: usize,
    seed: u64,
) -> Result<Bootstrap, String> {
    let (mut state, mut fits, mut sample) = (seed, Vec::new(), Vec::with_capacity(rows.len()));
    for _ in 0..n {
        sample.clear();
        for _ in 0..rows.len() {
            let k = (crate::lcg_unit(&mut state) * rows.len() as f64) as usize;
            sample.push(rows[k.min(rows.len() - 1)]);
        }
        fits.extend(least_squares(effect, th, &sample).ok().map(|f| f.0));
    }
    if fits.len() < 2 {
        return Err(format!(
            "{} of {n} bootstrap resamples could be fitted",
            fits.len()
        ));
    }
    let pct = |mut v: Vec<f64>| [quantile(&mut v, 0.025), quantile(&mut v, 0.975)];
    let taus = |r: &Row| {
        fits.iter()
            .map(|b| eval(effect, *b, r).map_or(f64::INFINITY, |e| e.0))
            .collect()
    };
    let band: Vec<_> = rows.iter().map(|r| pct(taus(r))).collect();
    Ok(Bootstrap {
        resamples: n,
        failed: n - fits.len(),
        seed,
        ci: (0..effect.params())
            .map(|i| pct(fits.iter().map(|b| b[i]).collect()))
            .collect(),
        tau_rel: spread(effect, nominal, rows, &band),
    })
}

/// Decimals that resolve a tenth of the standard error `se`.
fn decimals(se: f64) -> usize {
    if se > 0.0 && se.is_finite() {
        (1.0 - se.log10().floor()).clamp(1.0, 10.0) as usize
    } else {
        6
    }
}

fn span(r: [f64; 2]) -> String {
    if r[0] == r[1] {
        num_p(r[0], 3)
    } else {
        format!("{}-{}", num_p(r[0], 3), num_p(r[1], 3))
    }
}

/// What a scenario fragment may hold (the snippet is checked against it).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Fragment {
    aero: Option<AeroConfig>,
    uncertainty: UncertaintyConfig,
}

impl TauFit {
    /// The figure for `[uncertainty] tau_rel`: the larger of the covariance
    /// and bootstrap spreads, rounded up to 3 decimals.
    pub fn tau_rel(&self) -> f64 {
        let b = self.bootstrap.as_ref().map_or(0.0, |b| b.tau_rel);
        ((self.tau_rel.max(b) * 1000.0).ceil() / 1000.0).min(TAU_REL_MAX)
    }

    /// Name, display factor and unit of coefficient `i` (`k2` in `unit`).
    fn label(&self, i: usize, unit: LengthUnit) -> (&'static str, f64, &'static str) {
        match (self.effect, i) {
            (Effect::Ground, _) => ("c", 1.0, ""),
            (Effect::Ceiling, 0) => ("k1", 1.0, ""),
            _ => ("k2", 1.0 / unit.metres(), unit_name(unit)),
        }
    }

    /// Coefficient `i` as `(name, value, [lo, hi], " unit")`, text in display units.
    fn shown(&self, i: usize, unit: LengthUnit, ci: [f64; 2]) -> [String; 4] {
        let (name, k, u) = self.label(i, unit);
        let (e, d) = (self.params[i], decimals(k * self.params[i].se));
        [
            name.into(),
            num_p(k * e.value, d),
            format!("[{}, {}]", num_p(k * ci[0], d), num_p(k * ci[1], d)),
            if u.is_empty() {
                u.into()
            } else {
                format!(" {u}")
            },
        ]
    }

    /// A readable report, `k2` in `unit`.
    pub fn summary(&self, unit: LengthUnit) -> String {
        let mut s = format!(
            "{} effect, eq. ({}): {} rows ({} free-air rows), z {} m, R {} m\n",
            self.effect,
            self.effect.eq(),
            self.n,
            self.reference_rows,
            span(self.z_m),
            span(self.r_m)
        );
        for (i, e) in self.params.iter().enumerate() {
            let [name, v, ci, u] = self.shown(i, unit, e.ci);
            let k = self.label(i, unit).1;
            let se = num_p(k * e.se, decimals(k * e.se));
            s += &format!("  {name} = {v}{u}   s.e. {se}{u}   95 % CI {ci}{u}\n");
        }
        s += &format!(
            "  residual RMS {} % of tau; intervals with t(0.975, {}) = {:.3}\n",
            num_p(100.0 * self.rms, 2),
            self.n - self.params.len(),
            self.t
        );
        let mut rel = format!("  tau_rel {:.4} (covariance band)", self.tau_rel);
        if let Some(b) = &self.bootstrap {
            s += &format!(
                "  bootstrap: {} resamples (seed {}, {} not fitted), 95 %:",
                b.resamples, b.seed, b.failed
            );
            for (i, ci) in b.ci.iter().enumerate() {
                let [name, _, ci, u] = self.shown(i, unit, *ci);
                s += &format!(" {name} {ci}{u}");
            }
            s += "\n";
            rel += &format!(", {:.4} (bootstrap band)", b.tau_rel);
        }
        s += &format!(
            "{rel}: tau_rel = {:.3} spans the 95 % band of tau at every measured distance\n",
            self.tau_rel()
        );
        if self.tau_rel() >= TAU_REL_MAX {
            s += "  (capped: even tau_rel = 0.9, the largest a scenario takes, does not span the band)\n";
        }
        if self.effect == Effect::Ground {
            s += "  the scenario format has no key for c: scenarios fly c = 1, so tau_rel is taken around 1\n";
        }
        s
    }

    /// The TOML lines a scenario can include (`k2` in `unit`), checked
    /// against the scenario's `[aero]` and `[uncertainty]` tables.
    pub fn snippet(&self, unit: LengthUnit) -> Result<String, FitError> {
        let mut s = format!(
            "# arslrm fit-tau: {} effect, eq. ({}), {} rows, z {} m, R {} m\n",
            self.effect,
            self.effect.eq(),
            self.n,
            span(self.z_m),
            span(self.r_m)
        );
        if self.effect == Effect::Ground {
            let [_, v, ci, _] = self.shown(0, unit, self.params[0].ci);
            s += &format!("# c = {v}, 95 % CI {ci}, in tau = 1/(1 - c (R/4z)^2) (eq. 8: c = 1). The scenario format has\n");
            s += "# no key for c: scenarios fly c = 1; tau_rel spans the fit's band around it (and spreads k1, k2 too).\n";
        } else {
            s += "[aero]\n";
            for (i, e) in self.params.iter().enumerate() {
                let [name, v, ci, u] = self.shown(i, unit, e.ci);
                let u = if u.is_empty() { u } else { format!("{u},") };
                s += &format!("{name} = {v}   #{u} 95 % CI {ci}\n");
            }
            s += &format!("k2_unit = \"{}\"\n\n", unit_name(unit));
        }
        s += &format!("[uncertainty]\ntau_rel = {:.3}   # spans the 95 % band of tau at the measured distances\n", self.tau_rel());
        let bad = |field: String, message: String| FitError::Unusable { field, message };
        let f: Fragment = toml::from_str(&s).map_err(|e| bad("snippet".into(), e.to_string()))?;
        if let Some(a) = f.aero {
            a.validate()
                .map_err(|e| bad(format!("aero.{}", e.field), e.message))?;
        }
        f.uncertainty
            .validate()
            .map_err(|e| bad(format!("uncertainty.{}", e.field), e.message))?;
        Ok(s)
    }
}

fn unit_name(u: LengthUnit) -> &'static str {
    match u {
        LengthUnit::M => "m",
        LengthUnit::Cm => "cm",
        LengthUnit::Mm => "mm",
    }
}

#[cfg(test)]
mod tests;
