//! Dormand-Prince 8(5,3) explicit Runge-Kutta integrator with 7th-order dense output.
//!
//! The method of Dormand & Prince (1980) as implemented in Hairer's DOP853 code: a 12-stage
//! 8th-order solution, an error estimate that blends a 5th- and a 3rd-order embedded solution
//! (err = |h| err5^2 / sqrt(err5^2 + 0.01 err3^2), RMS norm scaled by atol + rtol |y|), and a
//! continuous extension of order 7 that costs three extra stages per step where output is needed.
//!
//! References: E. Hairer, S. P. Norsett & G. Wanner (1993), "Solving Ordinary Differential
//! Equations I", 2nd ed., Springer, sec. II.10 (the tableau, Table 10.x, and the DOP853 code,
//! routines `dp86co`, `contd8`, `hinit`); J. R. Dormand & P. J. Prince (1980), J. Comput. Appl.
//! Math. 6, 19. The coefficients below are those of Hairer's `dop853.f`.
//!
//! The integrator is pure: it knows nothing of potentials. Callers that integrate through a
//! short, violent event (a subhalo's closest approach) pass it as a [`StepWindow`], so the
//! adaptive step cannot step over it: the integration is split at the window's edges and
//! the step is capped inside it.
//!
//! Why not the `ode_solvers` crate (its `Dop853` is the same Hairer method)? Checked on
//! 2026-12-15 against ode_solvers 0.6.2 (its source and `cargo tree` in a scratch crate):
//! - it depends on nalgebra 0.34.2, the program on 0.35 (DEPENDENCIES.md): a second nalgebra in
//!   the build, and its state vectors would be converted at every call;
//! - output at arbitrary times (the encounter times and t_enc + each delay of
//!   `flyby::FlybySetup::unperturbed`) exists only as `OutputType::Continuous`, which keeps the
//!   dense-output coefficients of every step of the run (`ContinuousOutputModel`), memory
//!   proportional to the steps, where this integrator evaluates the interpolant only in the
//!   steps that contain a requested time; `OutputType::Dense` gives equidistant times only;
//! - its step control has one global `h_max` and no window, so a [`StepWindow`] would become
//!   three integrations glued by hand;
//! - switching would move every flyby number by the integration tolerance (another step
//!   sequence), not by rounding, and the flyby results are pinned by tests and docs/findings.md.
//!
//! So this module stays, tested against Kepler orbits and convergence order
//! (tests/physics/orbit_integrator.rs).

// The coefficients are quoted with Hairer's digits; index loops over the N components read
// like the formulas.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

/// Nodes c_i (Hairer's c2..c16; c14..c16 are the dense-output stages).
const C: [f64; 16] = [
    0.0,
    0.526_001_519_587_677_318_785_587_544_488e-1,
    0.789_002_279_381_515_978_178_381_316_732e-1,
    0.118_350_341_907_227_396_726_757_197_510,
    0.281_649_658_092_772_603_273_242_802_490,
    0.333_333_333_333_333_333_333_333_333_333,
    0.25,
    0.307_692_307_692_307_692_307_692_307_692,
    0.651_282_051_282_051_282_051_282_051_282,
    0.6,
    0.857_142_857_142_857_142_857_142_857_142,
    1.0,
    1.0,
    0.1,
    0.2,
    0.777_777_777_777_777_777_777_777_777_778,
];

/// The Runge-Kutta matrix a_ij, row i = stage i (0-based), including the solution weights
/// (row 12, b_j) and the three dense-output stages (rows 13-15).
#[allow(clippy::excessive_precision)]
const A: [[f64; 15]; 16] = {
    let mut a = [[0.0; 15]; 16];
    a[1][0] = 5.26001519587677318785587544488e-2;
    a[2][0] = 1.97250569845378994544595329183e-2;
    a[2][1] = 5.91751709536136983633785987549e-2;
    a[3][0] = 2.95875854768068491816892993775e-2;
    a[3][2] = 8.87627564304205475450678981324e-2;
    a[4][0] = 2.41365134159266685502369798665e-1;
    a[4][2] = -8.84549479328286085344864962717e-1;
    a[4][3] = 9.24834003261792003115737966543e-1;
    a[5][0] = 3.7037037037037037037037037037e-2;
    a[5][3] = 1.70828608729473871279604482173e-1;
    a[5][4] = 1.25467687566822425016691814123e-1;
    a[6][0] = 3.7109375e-2;
    a[6][3] = 1.70252211019544039314978060272e-1;
    a[6][4] = 6.02165389804559606850219397283e-2;
    a[6][5] = -1.7578125e-2;
    a[7][0] = 3.70920001185047927108779319836e-2;
    a[7][3] = 1.70383925712239993810214054705e-1;
    a[7][4] = 1.07262030446373284651809199168e-1;
    a[7][5] = -1.53194377486244017527936158236e-2;
    a[7][6] = 8.27378916381402288758473766002e-3;
    a[8][0] = 6.24110958716075717114429577812e-1;
    a[8][3] = -3.36089262944694129406857109825;
    a[8][4] = -8.68219346841726006818189891453e-1;
    a[8][5] = 2.75920996994467083049415600797e1;
    a[8][6] = 2.01540675504778934086186788979e1;
    a[8][7] = -4.34898841810699588477366255144e1;
    a[9][0] = 4.77662536438264365890433908527e-1;
    a[9][3] = -2.48811461997166764192642586468;
    a[9][4] = -5.90290826836842996371446475743e-1;
    a[9][5] = 2.12300514481811942347288949897e1;
    a[9][6] = 1.52792336328824235832596922938e1;
    a[9][7] = -3.32882109689848629194453265587e1;
    a[9][8] = -2.03312017085086261358222928593e-2;
    a[10][0] = -9.3714243008598732571704021658e-1;
    a[10][3] = 5.18637242884406370830023853209;
    a[10][4] = 1.09143734899672957818500254654;
    a[10][5] = -8.14978701074692612513997267357;
    a[10][6] = -1.85200656599969598641566180701e1;
    a[10][7] = 2.27394870993505042818970056734e1;
    a[10][8] = 2.49360555267965238987089396762;
    a[10][9] = -3.0467644718982195003823669022;
    a[11][0] = 2.27331014751653820792359768449;
    a[11][3] = -1.05344954667372501984066689879e1;
    a[11][4] = -2.00087205822486249909675718444;
    a[11][5] = -1.79589318631187989172765950534e1;
    a[11][6] = 2.79488845294199600508499808837e1;
    a[11][7] = -2.85899827713502369474065508674;
    a[11][8] = -8.87285693353062954433549289258;
    a[11][9] = 1.23605671757943030647266201528e1;
    a[11][10] = 6.43392746015763530355970484046e-1;
    // Row 12: the 8th-order weights b_j.
    a[12][0] = 5.42937341165687622380535766363e-2;
    a[12][5] = 4.45031289275240888144113950566;
    a[12][6] = 1.89151789931450038304281599044;
    a[12][7] = -5.8012039600105847814672114227;
    a[12][8] = 3.1116436695781989440891606237e-1;
    a[12][9] = -1.52160949662516078556178806805e-1;
    a[12][10] = 2.01365400804030348374776537501e-1;
    a[12][11] = 4.47106157277725905176885569043e-2;
    // Rows 13-15: dense-output stages (column 12 is f at the new point).
    a[13][0] = 5.61675022830479523392909219681e-2;
    a[13][6] = 2.53500210216624811088794765333e-1;
    a[13][7] = -2.46239037470802489917441475441e-1;
    a[13][8] = -1.24191423263816360469010140626e-1;
    a[13][9] = 1.5329179827876569731206322685e-1;
    a[13][10] = 8.20105229563468988491666602057e-3;
    a[13][11] = 7.56789766054569976138603589584e-3;
    a[13][12] = -8.298e-3;
    a[14][0] = 3.18346481635021405060768473261e-2;
    a[14][5] = 2.83009096723667755288322961402e-2;
    a[14][6] = 5.35419883074385676223797384372e-2;
    a[14][7] = -5.49237485713909884646569340306e-2;
    a[14][10] = -1.08347328697249322858509316994e-4;
    a[14][11] = 3.82571090835658412954920192323e-4;
    a[14][12] = -3.40465008687404560802977114492e-4;
    a[14][13] = 1.41312443674632500278074618366e-1;
    a[15][0] = -4.28896301583791923408573538692e-1;
    a[15][5] = -4.69762141536116384314449447206;
    a[15][6] = 7.68342119606259904184240953878;
    a[15][7] = 4.06898981839711007970213554331;
    a[15][8] = 3.56727187455281109270669543021e-1;
    a[15][12] = -1.39902416515901462129418009734e-3;
    a[15][13] = 2.9475147891527723389556272149;
    a[15][14] = -9.15095847217987001081870187138;
    a
};

/// Hairer's bhh: the 3rd-order embedded weights (stages 1, 9, 12).
#[allow(clippy::excessive_precision)]
const BHH: [f64; 3] = [
    0.244094488188976377952755905512,
    0.733846688281611857341361741547,
    0.220588235294117647058823529412e-1,
];

/// Hairer's er1..er12: weights of the 5th-order error estimate.
#[allow(clippy::excessive_precision)]
const E5: [f64; 12] = [
    0.1312004499419488073250102996e-1,
    0.0,
    0.0,
    0.0,
    0.0,
    -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
];

/// Hairer's d4.., d5.., d6.., d7..: the order-7 continuous extension (columns 0..15 = stages,
/// column 12 = f at the new point).
#[allow(clippy::excessive_precision)]
const D: [[f64; 16]; 4] = {
    let mut d = [[0.0; 16]; 4];
    d[0][0] = -0.84289382761090128651353491142e1;
    d[0][5] = 0.56671495351937776962531783590;
    d[0][6] = -0.30689499459498916912797304727e1;
    d[0][7] = 0.23846676565120698287728149680e1;
    d[0][8] = 0.21170345824450282767155149946e1;
    d[0][9] = -0.87139158377797299206789907490;
    d[0][10] = 0.22404374302607882758541771650e1;
    d[0][11] = 0.63157877876946881815570249290;
    d[0][12] = -0.88990336451333310820698117400e-1;
    d[0][13] = 0.18148505520854727256656404962e2;
    d[0][14] = -0.91946323924783554000451984436e1;
    d[0][15] = -0.44360363875948939664310572000e1;
    d[1][0] = 0.10427508642579134603413151009e2;
    d[1][5] = 0.24228349177525818288430175319e3;
    d[1][6] = 0.16520045171727028198505394887e3;
    d[1][7] = -0.37454675472269020279518312152e3;
    d[1][8] = -0.22113666853125306036270938578e2;
    d[1][9] = 0.77334326684722638389603898808e1;
    d[1][10] = -0.30674084731089398182061213626e2;
    d[1][11] = -0.93321305264302278729567221706e1;
    d[1][12] = 0.15697238121770843886131091075e2;
    d[1][13] = -0.31139403219565177677282850411e2;
    d[1][14] = -0.93529243588444783865713862664e1;
    d[1][15] = 0.35816841486394083752465898540e2;
    d[2][0] = 0.19985053242002433820987653617e2;
    d[2][5] = -0.38703730874935176555105901742e3;
    d[2][6] = -0.18917813819516756882830838328e3;
    d[2][7] = 0.52780815920542364900561016686e3;
    d[2][8] = -0.11573902539959630126141871134e2;
    d[2][9] = 0.68812326946963000169666922661e1;
    d[2][10] = -0.10006050966910838403183860980e1;
    d[2][11] = 0.77771377980534432092869265740;
    d[2][12] = -0.27782057523535084065932004339e1;
    d[2][13] = -0.60196695231264120758267380846e2;
    d[2][14] = 0.84320405506677161018159903784e2;
    d[2][15] = 0.11992291136182789328035130030e2;
    d[3][0] = -0.25693933462703749003312586129e2;
    d[3][5] = -0.15418974869023643374053993627e3;
    d[3][6] = -0.23152937917604549567536039109e3;
    d[3][7] = 0.35763911791061412378285349910e3;
    d[3][8] = 0.93405324183624310003907691704e2;
    d[3][9] = -0.37458323136451633156875139351e2;
    d[3][10] = 0.10409964950896230045147246184e3;
    d[3][11] = 0.29840293426660503123344363579e2;
    d[3][12] = -0.43533456590011143754432175058e2;
    d[3][13] = 0.96324553959188282948394950600e2;
    d[3][14] = -0.39177261675615439165231486172e2;
    d[3][15] = -0.14972683625798562581422125276e3;
    d
};

/// Why an integration stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    #[error("more than {max_steps} steps before reaching t = {t_end} (stopped at t = {t})")]
    TooManySteps {
        max_steps: usize,
        t: f64,
        t_end: f64,
    },
    #[error(
        "step size underflow at t = {t} (h = {h:e}): the right-hand side is too stiff or singular"
    )]
    StepTooSmall { t: f64, h: f64 },
    #[error("the state became non-finite at t = {t}")]
    NonFinite { t: f64 },
}

/// An interval [start, end] inside which the step may not exceed `max_step` (and at whose edges
/// the integration is split), e.g. a subhalo's closest approach. Times in the caller's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepWindow {
    pub start: f64,
    pub end: f64,
    pub max_step: f64,
}

/// Adaptive DOP853 settings: relative and absolute tolerances, the largest step, the step budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop853 {
    pub rtol: f64,
    pub atol: f64,
    pub max_step: f64,
    pub max_steps: usize,
}

/// What an adaptive integration returns: the final state, the states at the requested output
/// times (dense output, in the order given), and the work done.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution<const N: usize> {
    pub t: f64,
    pub y: [f64; N],
    pub outputs: Vec<[f64; N]>,
    pub accepted_steps: usize,
    pub rejected_steps: usize,
    pub evaluations: usize,
}

/// One Runge-Kutta step: the 8th-order solution, f at the new point and the 13 stage derivatives.
struct RawStep<const N: usize> {
    y_new: [f64; N],
    k: [[f64; N]; 16],
}

#[inline]
fn stage_state<const N: usize>(y: &[f64; N], h: f64, k: &[[f64; N]; 16], row: usize) -> [f64; N] {
    let mut out = *y;
    for (j, kj) in k.iter().enumerate().take(row) {
        let a = A[row][j];
        if a != 0.0 {
            for n in 0..N {
                out[n] += h * a * kj[n];
            }
        }
    }
    out
}

/// The 12 stages from (t, y) with f(t, y) = k1, and f at the new point (stage 13, FSAL).
#[inline]
fn rk_step<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
) -> RawStep<N> {
    let mut k = [[0.0; N]; 16];
    k[0] = *k1;
    for s in 1..12 {
        let ys = stage_state(y, h, &k, s);
        k[s] = f(t + C[s] * h, &ys);
    }
    let y_new = stage_state(y, h, &k, 12);
    k[12] = f(t + h, &y_new);
    RawStep { y_new, k }
}

/// Hairer's scaled error norm of a step (< 1 means accept).
fn error_norm<const N: usize>(
    step: &RawStep<N>,
    y: &[f64; N],
    h: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    let (mut err5, mut err3) = (0.0, 0.0);
    for n in 0..N {
        let sk = atol + rtol * y[n].abs().max(step.y_new[n].abs());
        let mut e5 = 0.0;
        for (j, e) in E5.iter().enumerate() {
            e5 += e * step.k[j][n];
        }
        // err3 = sum_j (b_j - bhh_j) k_j: bhh sits on stages 1, 9 and 12.
        let mut e3 = 0.0;
        for j in 0..12 {
            e3 += A[12][j] * step.k[j][n];
        }
        e3 -= BHH[0] * step.k[0][n] + BHH[1] * step.k[8][n] + BHH[2] * step.k[11][n];
        err5 += (e5 / sk) * (e5 / sk);
        err3 += (e3 / sk) * (e3 / sk);
    }
    if err5 == 0.0 && err3 == 0.0 {
        return 0.0;
    }
    let deno = err5 + 0.01 * err3;
    h.abs() * err5 / (deno * N as f64).sqrt()
}

/// The 7th-order dense-output polynomial of one accepted step (Hairer's `contd8`).
struct DenseStep<const N: usize> {
    t_old: f64,
    h: f64,
    y_old: [f64; N],
    rcont: [[f64; N]; 7],
}

impl<const N: usize> DenseStep<N> {
    fn new<F: FnMut(f64, &[f64; N]) -> [f64; N]>(
        f: &mut F,
        t_old: f64,
        y_old: &[f64; N],
        h: f64,
        step: &mut RawStep<N>,
    ) -> Self {
        for s in 13..16 {
            let ys = stage_state(y_old, h, &step.k, s);
            step.k[s] = f(t_old + C[s] * h, &ys);
        }
        let mut rcont = [[0.0; N]; 7];
        for n in 0..N {
            let dy = step.y_new[n] - y_old[n];
            let bspl = h * step.k[0][n] - dy;
            rcont[0][n] = dy;
            rcont[1][n] = bspl;
            rcont[2][n] = dy - h * step.k[12][n] - bspl;
            for (r, drow) in D.iter().enumerate() {
                let mut acc = 0.0;
                for (j, d) in drow.iter().enumerate() {
                    acc += d * step.k[j][n];
                }
                rcont[3 + r][n] = h * acc;
            }
        }
        Self {
            t_old,
            h,
            y_old: *y_old,
            rcont,
        }
    }

    /// y(t) for t in the step: y_old + s(r0 + s1(r1 + s(r2 + s1(r3 + s(r4 + s1(r5 + s r6)))))).
    fn at(&self, t: f64) -> [f64; N] {
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let mut out = [0.0; N];
        for n in 0..N {
            let r = |i: usize| self.rcont[i][n];
            let inner = r(3) + s * (r(4) + s1 * (r(5) + s * r(6)));
            out[n] = self.y_old[n] + s * (r(0) + s1 * (r(1) + s * (r(2) + s1 * inner)));
        }
        out
    }
}

fn rms_scaled<const N: usize>(v: &[f64; N], y: &[f64; N], rtol: f64, atol: f64) -> f64 {
    let mut s = 0.0;
    for n in 0..N {
        let sk = atol + rtol * y[n].abs();
        s += (v[n] / sk).powi(2);
    }
    (s / N as f64).sqrt()
}

impl Dop853 {
    /// Tolerances rtol = atol = `tolerance`, no step cap, a budget of 10^7 steps.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            rtol: tolerance,
            atol: tolerance,
            max_step: f64::INFINITY,
            max_steps: 10_000_000,
        }
    }

    /// Hairer's `hinit`: a first step from the local scale of y, f and f's change over a trial step.
    fn initial_step<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
        &self,
        f: &mut F,
        t0: f64,
        y0: &[f64; N],
        f0: &[f64; N],
        span: f64,
    ) -> f64 {
        let d0 = rms_scaled(y0, y0, self.rtol, self.atol);
        let d1 = rms_scaled(f0, y0, self.rtol, self.atol);
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(span).min(self.max_step);
        let mut y1 = *y0;
        for n in 0..N {
            y1[n] += h0 * f0[n];
        }
        let f1 = f(t0 + h0, &y1);
        let mut df = [0.0; N];
        for n in 0..N {
            df[n] = f1[n] - f0[n];
        }
        let d2 = rms_scaled(&df, y0, self.rtol, self.atol) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 8.0)
        };
        (100.0 * h0).min(h1).min(span).min(self.max_step)
    }

    /// Integrate y' = f(t, y) from (t0, y0) to t_end > t0. The states at `outputs` (any order,
    /// each in [t0, t_end]) come from the dense output. The step lands exactly on each window edge
    /// and never exceeds the window's `max_step` inside it.
    pub fn integrate<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
        &self,
        f: F,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        windows: &[StepWindow],
        outputs: &[f64],
    ) -> Result<Solution<N>, IntegrationError> {
        self.integrate_with_events(f, t0, y0, t_end, windows, outputs, &[], |_, _, _| {})
    }

    /// [`Self::integrate`] with events: the step lands exactly on each time of `events` (any
    /// order; those outside (t0, t_end) are ignored) and calls `at_event(i, t, &y)` there for
    /// event i, in time order, before it goes on. The callback may change what `f` computes
    /// (through state both share, e.g. a `RefCell`): f(t, y) is evaluated afresh after the
    /// events of a time, so the next step starts from the new right-hand side; a change that
    /// is not continuous in t then acts as an impulse at the event, which is the caller's to
    /// avoid (`montecarlo::orbits` switches each subhalo on smoothly from zero).
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_with_events<
        const N: usize,
        F: FnMut(f64, &[f64; N]) -> [f64; N],
        E: FnMut(usize, f64, &[f64; N]),
    >(
        &self,
        mut f: F,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        windows: &[StepWindow],
        outputs: &[f64],
        events: &[f64],
        mut at_event: E,
    ) -> Result<Solution<N>, IntegrationError> {
        let mut event_order: Vec<usize> = (0..events.len())
            .filter(|&i| events[i] > t0 && events[i] < t_end)
            .collect();
        event_order.sort_by(|&a, &b| events[a].total_cmp(&events[b]));
        let mut next_event = 0;
        // Segment boundaries: window edges inside (t0, t_end), sorted.
        let mut stops: Vec<f64> = windows
            .iter()
            .flat_map(|w| [w.start, w.end])
            .filter(|&s| s > t0 && s < t_end)
            .collect();
        stops.extend(event_order.iter().map(|&i| events[i]));
        stops.push(t_end);
        stops.sort_by(f64::total_cmp);
        stops.dedup();

        let mut order: Vec<usize> = (0..outputs.len()).collect();
        order.sort_by(|&a, &b| outputs[a].total_cmp(&outputs[b]));
        let mut out = vec![[f64::NAN; N]; outputs.len()];
        let mut next_out = 0;
        while next_out < order.len() && outputs[order[next_out]] <= t0 {
            out[order[next_out]] = y0;
            next_out += 1;
        }

        let mut t = t0;
        let mut y = y0;
        let mut k1 = f(t, &y);
        let mut evaluations = 1;
        let mut h = self.initial_step(&mut f, t, &y, &k1, t_end - t0);
        evaluations += 1;
        let (mut accepted, mut rejected) = (0usize, 0usize);
        let mut last_rejected = false;

        for &stop in &stops {
            let mid = 0.5 * (t + stop);
            let cap = windows
                .iter()
                .filter(|w| w.start <= mid && mid <= w.end)
                .fold(self.max_step, |m, w| m.min(w.max_step));
            while t < stop {
                if accepted + rejected >= self.max_steps {
                    return Err(IntegrationError::TooManySteps {
                        max_steps: self.max_steps,
                        t,
                        t_end,
                    });
                }
                h = h.min(cap);
                let landing = t + h >= stop - 1e-14 * stop.abs().max(h);
                if landing {
                    h = stop - t;
                }
                if h <= 1e-14 * t.abs().max(1e-300) {
                    return Err(IntegrationError::StepTooSmall { t, h });
                }
                let mut step = rk_step(&mut f, t, &y, &k1, h);
                evaluations += 12;
                let err = error_norm(&step, &y, h, self.rtol, self.atol);
                if !err.is_finite() {
                    if step.y_new.iter().all(|v| v.is_finite()) {
                        return Err(IntegrationError::NonFinite { t });
                    }
                    h *= 0.2;
                    rejected += 1;
                    last_rejected = true;
                    continue;
                }
                // Hairer: fac = err^(1/8) / safe, h_new = h / fac clamped to [h/3, 6h].
                let mut factor = if err == 0.0 {
                    6.0
                } else {
                    (0.9 * err.powf(-1.0 / 8.0)).clamp(1.0 / 3.0, 6.0)
                };
                if err <= 1.0 {
                    let t_new = if landing { stop } else { t + h };
                    if next_out < order.len() && outputs[order[next_out]] <= t_new {
                        let dense = DenseStep::new(&mut f, t, &y, h, &mut step);
                        evaluations += 3;
                        while next_out < order.len() && outputs[order[next_out]] <= t_new {
                            let to = outputs[order[next_out]];
                            out[order[next_out]] = if to == t_new {
                                step.y_new
                            } else {
                                dense.at(to)
                            };
                            next_out += 1;
                        }
                    }
                    if last_rejected {
                        factor = factor.min(1.0);
                    }
                    t = t_new;
                    y = step.y_new;
                    k1 = step.k[12];
                    accepted += 1;
                    last_rejected = false;
                    h *= factor;
                } else {
                    h *= factor.min(1.0);
                    rejected += 1;
                    last_rejected = true;
                }
            }
            if next_event < event_order.len() && events[event_order[next_event]] <= stop {
                while next_event < event_order.len() && events[event_order[next_event]] <= stop {
                    at_event(event_order[next_event], t, &y);
                    next_event += 1;
                }
                k1 = f(t, &y);
                evaluations += 1;
            }
        }
        Ok(Solution {
            t,
            y,
            outputs: out,
            accepted_steps: accepted,
            rejected_steps: rejected,
            evaluations,
        })
    }
}

/// `n` fixed steps of size h of the 8th-order DOP853 solution (no error control), for
/// convergence-order tests and comparisons.
pub fn fixed_steps<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    h: f64,
    n: usize,
) -> [f64; N] {
    let mut y = y0;
    let mut k1 = f(t0, &y);
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let step = rk_step(&mut f, t, &y, &k1, h);
        y = step.y_new;
        k1 = step.k[12];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tableau_rows_sum_to_their_nodes() {
        // Consistency sum_j a_ij = c_i for every stage (Hairer et al. 1993, eq. II.1.9).
        for i in 1..16 {
            let row: f64 = A[i].iter().sum();
            let c = if i == 12 { 1.0 } else { C[i] };
            assert!((row - c).abs() < 1e-13, "row {i}: {row} vs {c}");
        }
    }

    #[test]
    fn exponential_decay_is_integrated_to_tolerance_with_dense_output() {
        let sol = Dop853::with_tolerance(1e-12)
            .integrate(
                |_t, y: &[f64; 1]| [-y[0]],
                0.0,
                [1.0],
                5.0,
                &[],
                &[0.37, 2.5, 4.99],
            )
            .unwrap();
        assert!((sol.y[0] - (-5f64).exp()).abs() < 1e-11);
        for (i, &t) in [0.37f64, 2.5, 4.99].iter().enumerate() {
            assert!((sol.outputs[i][0] - (-t).exp()).abs() < 1e-11, "t = {t}");
        }
    }
}
