//! The numeric block LDLᵀ (up-looking, static 1×1 / 2×2 pivots) and the solve.

use crate::symbolic::{Symbolic, NONE};
use crate::{Inertia, LdlError, Settings};

/// Scratch of the numeric factorisation, sized once per pattern.
#[derive(Clone, Debug, Default)]
pub(crate) struct Work {
    y: Vec<f64>,
    mark: Vec<u32>,
    yidx: Vec<u32>,
    elim: Vec<u32>,
    lnext: Vec<u32>,
    rmax: Vec<f64>,
}

impl Work {
    pub fn resize(&mut self, n: usize) {
        self.y.clear();
        self.y.resize(2 * n, 0.0);
        self.mark.clear();
        self.mark.resize(n, NONE);
        self.yidx.resize(n, 0);
        self.elim.resize(n, 0);
        self.lnext.resize(n, 0);
        self.rmax.resize(n, 0.0);
    }
}

/// Adds the triplet values into the permuted upper triangle `ax`; returns `max |ax|`.
pub(crate) fn scatter(sym: &Symbolic, values: &[f64], ax: &mut [f64]) -> f64 {
    ax.fill(0.0);
    for (&v, &m) in values.iter().zip(&sym.map) {
        ax[m as usize] += v;
    }
    ax.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Symmetric equilibration `A ← S A S` in place (`passes` rounds of `s_i ← s_i / sqrt(max_j
/// |a_ij|)`, Ruiz's scaling in the ∞-norm); `scale` receives `S` (per position). Returns
/// `max |a_ij|` of the scaled matrix.
pub(crate) fn equilibrate(
    sym: &Symbolic,
    ax: &mut [f64],
    passes: usize,
    work: &mut Work,
    scale: &mut [f64],
) -> f64 {
    let n = sym.n;
    let (ap, ai) = (&sym.ap, &sym.ai);
    scale.fill(1.0);
    let rmax = &mut work.rmax[..n];
    // Each pass reads |a_ij| s_i s_j; the scaling is applied once at the end.
    for _ in 0..passes {
        rmax.fill(0.0);
        for col in 0..n {
            let sc = scale[col];
            for p in ap[col]..ap[col + 1] {
                let i = ai[p as usize] as usize;
                let v = (ax[p as usize] * scale[i] * sc).abs();
                rmax[i] = rmax[i].max(v);
                rmax[col] = rmax[col].max(v);
            }
        }
        for (d, s) in rmax.iter().zip(scale.iter_mut()) {
            if *d > 0.0 {
                *s /= d.sqrt();
            }
        }
    }
    if passes > 0 {
        for col in 0..n {
            let sc = scale[col];
            for p in ap[col]..ap[col + 1] {
                ax[p as usize] *= scale[ai[p as usize] as usize] * sc;
            }
        }
    }
    ax.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Whether the current pairing still suits the (scattered, equilibrated) values: every 1×1
/// pivot has a nonzero diagonal (`|a_kk| > tol · max_j |a_kj|`) unless no unpaired neighbour
/// could take it, and every pair's coupling `|a_k,k+1|` is at least `1e-3` of the larger of
/// its two rows' largest off-diagonal magnitudes.
pub(crate) fn pairing_acceptable(sym: &Symbolic, ax: &[f64], tol: f64, work: &mut Work) -> bool {
    let n = sym.n;
    let (ap, ai, bsize) = (&sym.ap, &sym.ai, &sym.bsize);
    let (diag, offmax) = work.y.split_at_mut(n);
    let offmax = &mut offmax[..n];
    let coupling = &mut work.rmax[..n];
    let pairable = &mut work.mark[..n];
    diag.fill(0.0);
    offmax.fill(0.0);
    coupling.fill(0.0);
    pairable.fill(0);
    for col in 0..n {
        for p in ap[col]..ap[col + 1] {
            let i = ai[p as usize] as usize;
            let v = ax[p as usize];
            if i == col {
                diag[i] += v;
                continue;
            }
            offmax[i] = offmax[i].max(v.abs());
            offmax[col] = offmax[col].max(v.abs());
            if bsize[i] == 2 && col == i + 1 {
                coupling[i] += v;
            }
            if bsize[i] == 1 && bsize[col] == 1 && v != 0.0 {
                pairable[i] = 1;
                pairable[col] = 1;
            }
        }
    }
    let ok = (0..n).all(|k| match bsize[k] {
        1 => !(diag[k].abs() <= tol * offmax[k] && pairable[k] == 1),
        2 => coupling[k].abs() >= 1e-3 * offmax[k].max(offmax[k + 1]),
        _ => true,
    });
    // `factor` expects these cleared.
    work.y.fill(0.0);
    work.mark.fill(NONE);
    ok
}

/// Factorises; fills `li`, `lx` (length `nnz(L)`) and `dinv` (length `2n`: per position the
/// diagonal of D⁻¹ there and the off-diagonal to the next position, 0 for a 1×1 pivot).
// Small fixed-size block loops read best with indices.
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
pub(crate) fn factor(
    sym: &Symbolic,
    ax: &[f64],
    scale: f64,
    settings: &Settings,
    work: &mut Work,
    li: &mut [u32],
    lx: &mut [f64],
    dinv: &mut [f64],
) -> Result<Inertia, LdlError> {
    let n = sym.n;
    let (ap, ai, bsize, parent, lp) = (&sym.ap, &sym.ai, &sym.bsize, &sym.parent, &sym.lp);
    let Work {
        y,
        mark,
        yidx,
        elim,
        lnext,
        ..
    } = work;
    mark.fill(NONE);
    y.fill(0.0);
    lnext[..n].copy_from_slice(&lp[..n]);
    let zero = settings.zero_pivot * scale.max(f64::MIN_POSITIVE);
    let growth = 1.0 / settings.pivot_tolerance.clamp(f64::MIN_POSITIVE, 1.0);
    let mut inertia = Inertia::default();
    let lead = |i: usize| if bsize[i] == 0 { i - 1 } else { i };

    let mut k0 = 0usize;
    while k0 < n {
        let s = bsize[k0] as usize;
        let mut d = [[0.0f64; 2]; 2];
        let mut nreach = 0usize;
        // Scatter the block's columns of the upper triangle; collect the reach in the tree.
        for c in 0..s {
            let col = k0 + c;
            for p in ap[col]..ap[col + 1] {
                let i = ai[p as usize] as usize;
                let v = ax[p as usize];
                if i >= k0 {
                    let r = i - k0;
                    d[r][c] += v;
                    if r != c {
                        d[c][r] += v;
                    }
                    continue;
                }
                y[2 * i + c] += v;
                let mut jn = lead(i);
                let mut ne = 0usize;
                while jn != NONE as usize && jn < k0 && mark[jn] != k0 as u32 {
                    mark[jn] = k0 as u32;
                    elim[ne] = jn as u32;
                    ne += 1;
                    jn = parent[jn] as usize;
                }
                while ne > 0 {
                    ne -= 1;
                    yidx[nreach] = elim[ne];
                    nreach += 1;
                }
            }
        }
        // Eliminate with every block of the reach, descendants first.
        for q in (0..nreach).rev() {
            let j0 = yidx[q] as usize;
            let sj = bsize[j0] as usize;
            let mut x = [[0.0f64; 2]; 2]; // x[t][c] = y[j0 + t][c]
            for t in 0..sj {
                for c in 0..s {
                    x[t][c] = y[2 * (j0 + t) + c];
                    y[2 * (j0 + t) + c] = 0.0;
                }
            }
            for t in 0..sj {
                let col = j0 + t;
                for p in lp[col]..lnext[col] {
                    let i = li[p as usize] as usize;
                    let l = lx[p as usize];
                    for c in 0..s {
                        y[2 * i + c] -= l * x[t][c];
                    }
                }
            }
            // L(K, J) = x_Jᵀ D_J⁻¹ (s × sj).
            let dj = [
                [dinv[2 * j0], dinv[2 * j0 + 1]],
                [
                    dinv[2 * j0 + 1],
                    if sj == 2 { dinv[2 * j0 + 2] } else { 0.0 },
                ],
            ];
            let mut l = [[0.0f64; 2]; 2];
            for c in 0..s {
                for r in 0..sj {
                    let mut acc = 0.0;
                    for t in 0..sj {
                        acc += x[t][c] * dj[t][r];
                    }
                    if acc.abs() > growth {
                        return Err(LdlError::Singular {
                            position: k0,
                            rank: k0,
                        });
                    }
                    l[c][r] = acc;
                }
            }
            for c in 0..s {
                for c2 in 0..s {
                    let mut acc = 0.0;
                    for r in 0..sj {
                        acc += l[c][r] * x[r][c2];
                    }
                    d[c][c2] -= acc;
                }
            }
            for r in 0..sj {
                let col = j0 + r;
                for (c, lrow) in l.iter().enumerate().take(s) {
                    let p = lnext[col] as usize;
                    li[p] = (k0 + c) as u32;
                    lx[p] = lrow[r];
                    lnext[col] += 1;
                }
            }
            mark[j0] = NONE;
        }
        // The pivot block itself.
        if s == 1 {
            let dk = d[0][0];
            if dk.is_nan() || dk.abs() <= zero {
                return Err(LdlError::Singular {
                    position: k0,
                    rank: k0,
                });
            }
            dinv[2 * k0] = 1.0 / dk;
            dinv[2 * k0 + 1] = 0.0;
            if dk > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.negative += 1;
            }
        } else {
            let (a, b, c) = (d[0][0], 0.5 * (d[0][1] + d[1][0]), d[1][1]);
            let det = a * c - b * b;
            if !det.is_finite() || det.abs() <= zero * zero {
                return Err(LdlError::Singular {
                    position: k0,
                    rank: k0,
                });
            }
            dinv[2 * k0] = c / det;
            dinv[2 * k0 + 1] = -b / det;
            dinv[2 * k0 + 2] = a / det;
            dinv[2 * k0 + 3] = 0.0;
            if det < 0.0 {
                inertia.positive += 1;
                inertia.negative += 1;
            } else if a + c > 0.0 {
                inertia.positive += 2;
            } else {
                inertia.negative += 2;
            }
        }
        k0 += s;
    }
    Ok(inertia)
}

/// Borrowed factors: what a solve needs (the adapter keeps these in MA27's caller-owned arrays).
#[derive(Clone, Copy, Debug)]
pub struct FactorView<'a> {
    pub(crate) n: usize,
    pub(crate) refine: usize,
    pub(crate) perm: &'a [u32],
    pub(crate) bsize: &'a [u32],
    pub(crate) ap: &'a [u32],
    pub(crate) ai: &'a [u32],
    pub(crate) lp: &'a [u32],
    pub(crate) li: &'a [u32],
    pub(crate) ax: &'a [f64],
    pub(crate) lx: &'a [f64],
    pub(crate) dinv: &'a [f64],
    /// Symmetric scaling per position: the factors are of `S A S`.
    pub(crate) scale: &'a [f64],
}

impl FactorView<'_> {
    /// Dimension of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Length of the scratch [`FactorView::solve`] needs: `4 n`.
    pub fn work_len(&self) -> usize {
        4 * self.n
    }

    /// Solves `A x = b` in place (`b` in the original row order), with up to the configured
    /// number of iterative-refinement steps against the stored matrix while the componentwise
    /// backward error is above `2ε` and halves per step.
    pub fn solve(&self, b: &mut [f64], work: &mut [f64]) -> Result<(), LdlError> {
        let n = self.n;
        if b.len() != n {
            return Err(LdlError::LengthMismatch {
                what: "right-hand side",
                expected: n,
                got: b.len(),
            });
        }
        if work.len() < 4 * n {
            return Err(LdlError::LengthMismatch {
                what: "solve workspace",
                expected: 4 * n,
                got: work.len(),
            });
        }
        let (bp, rest) = work.split_at_mut(n);
        let (xp, rest) = rest.split_at_mut(n);
        let (r, rest) = rest.split_at_mut(n);
        let den = &mut rest[..n];
        for k in 0..n {
            bp[k] = self.scale[k] * b[self.perm[k] as usize];
        }
        xp.copy_from_slice(bp);
        self.solve_permuted(xp);
        // Refinement while the componentwise backward error
        // ω = max_i |r_i| / (|A| |x| + |b|)_i is above 2ε and falls by half each step
        // (LAPACK's `xSYRFS` rule): the relevant measure when the scales of the rows differ
        // by many orders, as an interior-point KKT matrix's do near the solution.
        let mut last = f64::INFINITY;
        for _ in 0..self.refine {
            // r = bp - A xp, den = |bp| + |A| |xp|
            r.copy_from_slice(bp);
            for (d, b) in den.iter_mut().zip(bp.iter()) {
                *d = b.abs();
            }
            for col in 0..n {
                let xc = xp[col];
                for p in self.ap[col]..self.ap[col + 1] {
                    let i = self.ai[p as usize] as usize;
                    let v = self.ax[p as usize];
                    r[i] -= v * xc;
                    den[i] += (v * xc).abs();
                    if i != col {
                        r[col] -= v * xp[i];
                        den[col] += (v * xp[i]).abs();
                    }
                }
            }
            let omega = r.iter().zip(den.iter()).fold(0.0f64, |m, (r, d)| {
                if *d > 0.0 {
                    m.max(r.abs() / d)
                } else if *r != 0.0 {
                    f64::INFINITY
                } else {
                    m
                }
            });
            if omega.is_nan() || omega <= 2.0 * f64::EPSILON || omega > 0.5 * last {
                break;
            }
            last = omega;
            self.solve_permuted(r);
            for (x, d) in xp.iter_mut().zip(r.iter()) {
                *x += d;
            }
        }
        for k in 0..n {
            b[self.perm[k] as usize] = self.scale[k] * xp[k];
        }
        Ok(())
    }

    /// `L D Lᵀ x = b` in the permuted order, in place.
    fn solve_permuted(&self, x: &mut [f64]) {
        let n = self.n;
        for j in 0..n {
            let xj = x[j];
            if xj != 0.0 {
                for p in self.lp[j]..self.lp[j + 1] {
                    x[self.li[p as usize] as usize] -= self.lx[p as usize] * xj;
                }
            }
        }
        let mut k = 0;
        while k < n {
            if self.bsize[k] == 2 {
                let (a, b, c) = (self.dinv[2 * k], self.dinv[2 * k + 1], self.dinv[2 * k + 2]);
                let (u, v) = (x[k], x[k + 1]);
                x[k] = a * u + b * v;
                x[k + 1] = b * u + c * v;
                k += 2;
            } else {
                x[k] *= self.dinv[2 * k];
                k += 1;
            }
        }
        for j in (0..n).rev() {
            let mut acc = x[j];
            for p in self.lp[j]..self.lp[j + 1] {
                acc -= self.lx[p as usize] * x[self.li[p as usize] as usize];
            }
            x[j] = acc;
        }
    }
}
