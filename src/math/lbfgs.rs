//! Limited-memory BFGS (Nocedal & Wright, Algorithm 7.4/7.5) with a backtracking Armijo line
//! search, for the smooth untangling energy of [`crate::quality::untangle`].
//!
//! Deterministic: every dot product is a sequential sum in index order (the vectors are a few
//! 10⁴ entries; the energy evaluation, not the algebra, is the cost and runs in parallel).
//! A curvature pair with `yᵀs ≤ 1e-12·|s||y|` is not stored (Armijo alone does not guarantee
//! positive curvature), so the two-loop recursion always yields a descent direction; if it
//! does not (rounding), the step falls back to steepest descent.

/// L-BFGS parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsConfig {
    /// Stored curvature pairs.
    pub memory: usize,
    /// Maximum iterations (line searches).
    pub max_iterations: u32,
    /// Stop when `|∇f|∞ ≤ gtol`.
    pub gtol: f64,
    /// Stop when the relative decrease of one iteration is below this.
    pub ftol: f64,
}

impl Default for LbfgsConfig {
    fn default() -> Self {
        LbfgsConfig {
            memory: 10,
            max_iterations: 200,
            gtol: 1e-10,
            ftol: 1e-12,
        }
    }
}

/// What a minimisation did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LbfgsReport {
    /// Iterations run.
    pub iterations: u32,
    /// Function evaluations.
    pub evaluations: u32,
    /// Final value.
    pub value: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `f` from `x` (updated in place). `f(x, g)` returns the value and writes the
/// gradient into `g`.
pub fn minimize(
    x: &mut [f64],
    mut f: impl FnMut(&[f64], &mut [f64]) -> f64,
    cfg: &LbfgsConfig,
) -> LbfgsReport {
    let n = x.len();
    let mut g = vec![0.0; n];
    let mut fx = f(x, &mut g);
    let mut report = LbfgsReport {
        iterations: 0,
        evaluations: 1,
        value: fx,
    };
    if n == 0 || !fx.is_finite() {
        return report;
    }
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut rho: Vec<f64> = Vec::new();
    let mut d = vec![0.0; n];
    let mut x_new = vec![0.0; n];
    let mut g_new = vec![0.0; n];
    let mut alpha = vec![0.0; cfg.memory.max(1)];
    for _ in 0..cfg.max_iterations {
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if gmax <= cfg.gtol {
            break;
        }
        // Two-loop recursion: d = −H g.
        d.copy_from_slice(&g);
        let m = s_hist.len();
        for i in (0..m).rev() {
            alpha[i] = rho[i] * dot(&s_hist[i], &d);
            for (dj, yj) in d.iter_mut().zip(&y_hist[i]) {
                *dj -= alpha[i] * yj;
            }
        }
        let gamma = if m > 0 {
            dot(&s_hist[m - 1], &y_hist[m - 1]) / dot(&y_hist[m - 1], &y_hist[m - 1])
        } else {
            1.0 / dot(&g, &g).sqrt()
        };
        for dj in d.iter_mut() {
            *dj *= gamma;
        }
        for i in 0..m {
            let beta = rho[i] * dot(&y_hist[i], &d);
            for (dj, sj) in d.iter_mut().zip(&s_hist[i]) {
                *dj += (alpha[i] - beta) * sj;
            }
        }
        for dj in d.iter_mut() {
            *dj = -*dj;
        }
        let mut slope = dot(&g, &d);
        if slope.partial_cmp(&0.0) != Some(std::cmp::Ordering::Less) {
            for (dj, gj) in d.iter_mut().zip(&g) {
                *dj = -gj / dot(&g, &g).sqrt();
            }
            slope = dot(&g, &d);
            s_hist.clear();
            y_hist.clear();
            rho.clear();
        }
        // Backtracking Armijo.
        let mut step = 1.0;
        let mut accepted = false;
        let mut f_new = fx;
        for _ in 0..40 {
            for i in 0..n {
                x_new[i] = x[i] + step * d[i];
            }
            f_new = f(&x_new, &mut g_new);
            report.evaluations += 1;
            if f_new.is_finite() && f_new <= fx + 1e-4 * step * slope {
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        report.iterations += 1;
        if !accepted {
            break;
        }
        let mut s: Vec<f64> = if s_hist.len() == cfg.memory.max(1) {
            rho.remove(0);
            y_hist.remove(0);
            s_hist.remove(0)
        } else {
            vec![0.0; n]
        };
        let mut y = vec![0.0; n];
        for i in 0..n {
            s[i] = x_new[i] - x[i];
            y[i] = g_new[i] - g[i];
        }
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() {
            rho.push(1.0 / sy);
            s_hist.push(s);
            y_hist.push(y);
        }
        x.copy_from_slice(&x_new);
        g.copy_from_slice(&g_new);
        let decrease = fx - f_new;
        fx = f_new;
        if decrease <= cfg.ftol * fx.abs().max(1e-300) {
            break;
        }
    }
    report.value = fx;
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_rosenbrock() {
        let mut x = vec![-1.2, 1.0];
        let r = minimize(
            &mut x,
            |x, g| {
                let (a, b) = (x[0], x[1]);
                g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
                g[1] = 200.0 * (b - a * a);
                (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
            },
            &LbfgsConfig {
                max_iterations: 500,
                ..LbfgsConfig::default()
            },
        );
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?} {r:?}"
        );
    }

    #[test]
    fn minimises_a_quadratic_exactly_enough() {
        // f = Σ (i+1) (x_i − i)², minimum at x_i = i.
        let mut x = vec![0.0; 20];
        minimize(
            &mut x,
            |x, g| {
                let mut f = 0.0;
                for i in 0..x.len() {
                    let w = (i + 1) as f64;
                    f += w * (x[i] - i as f64).powi(2);
                    g[i] = 2.0 * w * (x[i] - i as f64);
                }
                f
            },
            &LbfgsConfig::default(),
        );
        for (i, v) in x.iter().enumerate() {
            assert!((v - i as f64).abs() < 1e-6, "x[{i}] = {v}");
        }
    }
}
