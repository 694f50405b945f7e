/* Convexification of the exact-Hessian stage blocks, in place (see convexify.py).
 *
 * For each stage k, the dense symmetric block H_k (m x m, gathered from buf through
 * src[k*m*m + i*m + j], -1 = padding) is made positive definite. Common steps per stage:
 *   1. rows with no off-diagonal entry are eigenvectors: their diagonal is clipped directly;
 *   2. the remaining (coupled) sub-block is tested by a Cholesky factorisation of
 *      H - margin I: positive definite -> left unchanged;
 *   3. otherwise, with method 0 (eigenvalue clipping), H -> V diag(max(lambda, margin)) V':
 *      its eigenvalues (Householder tridiagonalisation + implicit QL without eigenvectors,
 *      the tred2 / tql2 pair of EISPACK as written in the public-domain JAMA library), the
 *      eigenvectors of those below margin only (inverse iteration on the dense block,
 *      orthogonalised within a cluster) and the low-rank update
 *      H += sum_{lambda_i < margin} (margin - lambda_i) v_i v_i' (lambda_i: Rayleigh
 *      quotient), which is V diag(max(lambda, margin)) V';
 *      with method 1 (modified Cholesky), H -> H + E = P' L D L' P, the factorisation of
 *      Gill, Murray and Wright (1981, "Practical Optimization", 4.4.2.2; Nocedal and Wright,
 *      "Numerical Optimization", 3.4) with symmetric pivoting on the largest remaining
 *      diagonal: d_j = max(|c_jj|, theta_j^2 / beta^2, margin), E diagonal and >= 0.
 * Returns the number of stages changed; a non-finite block stops everything (returns -1)
 * before any entry was written.
 */
#include <math.h>

#define MAXN 16

static int chol_ok(int n, const double *a, double margin) {
    double l[MAXN * MAXN];
    for (int j = 0; j < n; ++j) {
        double d = a[j * n + j] - margin;
        for (int k = 0; k < j; ++k) d -= l[j * n + k] * l[j * n + k];
        if (!(d > 0.0)) return 0;
        const double inv = 1.0 / sqrt(d);
        for (int i = j + 1; i < n; ++i) {
            double s = a[i * n + j];
            for (int k = 0; k < j; ++k) s -= l[i * n + k] * l[j * n + k];
            l[i * n + j] = s * inv;
        }
    }
    return 1;
}

/* Householder reduction of the symmetric V (n x n, row-major, overwritten) to tridiagonal
 * form: diagonal d, sub-diagonal e[1..n-1] (e[0] = 0). Eigenvalues only: the Householder
 * vectors are not accumulated. */
static void tridiagonal(int n, double *V, double *d, double *e) {
    for (int j = 0; j < n; ++j) d[j] = V[(n - 1) * n + j];
    for (int i = n - 1; i > 0; --i) {
        double scale = 0.0, h = 0.0;
        for (int k = 0; k < i; ++k) scale += fabs(d[k]);
        if (scale == 0.0) {
            e[i] = d[i - 1];
            for (int j = 0; j < i; ++j) {
                d[j] = V[(i - 1) * n + j];
                V[i * n + j] = 0.0;
                V[j * n + i] = 0.0;
            }
        } else {
            for (int k = 0; k < i; ++k) {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            double f = d[i - 1];
            double g = sqrt(h);
            if (f > 0) g = -g;
            e[i] = scale * g;
            h = h - f * g;
            d[i - 1] = f - g;
            for (int j = 0; j < i; ++j) e[j] = 0.0;
            for (int j = 0; j < i; ++j) {
                f = d[j];
                V[j * n + i] = f;
                g = e[j] + V[j * n + j] * f;
                for (int k = j + 1; k <= i - 1; ++k) {
                    g += V[k * n + j] * d[k];
                    e[k] += V[k * n + j] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for (int j = 0; j < i; ++j) {
                e[j] /= h;
                f += e[j] * d[j];
            }
            double hh = f / (h + h);
            for (int j = 0; j < i; ++j) e[j] -= hh * d[j];
            for (int j = 0; j < i; ++j) {
                f = d[j];
                g = e[j];
                for (int k = j; k <= i - 1; ++k) V[k * n + j] -= (f * e[k] + g * d[k]);
                d[j] = V[(i - 1) * n + j];
                V[i * n + j] = 0.0;
            }
        }
        d[i] = h;
    }
    for (int j = 0; j < n; ++j) d[j] = V[j * n + j];
    e[0] = 0.0;
}

/* Implicit QL on the tridiagonal (d, e), eigenvalues only (into d, unordered).
 * Returns 0 when an eigenvalue did not converge within 60 iterations. */
static int ql_values(int n, double *d, double *e) {
    for (int i = 1; i < n; ++i) e[i - 1] = e[i];
    e[n - 1] = 0.0;
    double f = 0.0, tst1 = 0.0;
    const double eps = 2.220446049250313e-16;
    for (int l = 0; l < n; ++l) {
        tst1 = fmax(tst1, fabs(d[l]) + fabs(e[l]));
        int m = l;
        while (m < n) {
            if (fabs(e[m]) <= eps * tst1) break;
            ++m;
        }
        if (m == n) m = n - 1;
        if (m > l) {
            int iter = 0;
            do {
                if (++iter > 60) return 0;
                double g = d[l];
                double p = (d[l + 1] - g) / (2.0 * e[l]);
                double r = sqrt(p * p + 1.0);
                if (p < 0) r = -r;
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                double dl1 = d[l + 1];
                double h = g - d[l];
                for (int i = l + 2; i < n; ++i) d[i] -= h;
                f += h;
                p = d[m];
                double c = 1.0, c2 = 1.0, c3 = 1.0, el1 = e[l + 1], s = 0.0, s2 = 0.0;
                for (int i = m - 1; i >= l; --i) {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = sqrt(p * p + e[i] * e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
            } while (fabs(e[l]) > eps * tst1);
        }
        d[l] = d[l] + f;
        e[l] = 0.0;
    }
    return 1;
}

/* Unit eigenvector x of the symmetric a (n x n) for the eigenvalue mu by inverse iteration
 * (LU of a - mu I with partial pivoting, tiny pivots replaced), orthogonal to the nq
 * vectors in q (the stage's eigenvectors found before: clustered eigenvalues). */
static void eigenvector(int n, const double *a, double mu, const double *q, int nq, double *x) {
    double lu[MAXN * MAXN], norm = 0.0;
    int piv[MAXN];
    for (int t = 0; t < n * n; ++t) {
        lu[t] = a[t];
        norm = fmax(norm, fabs(a[t]));
    }
    const double tiny = 1e-14 * (norm > 0.0 ? norm : 1.0);
    for (int i = 0; i < n; ++i) lu[i * n + i] -= mu;
    for (int j = 0; j < n; ++j) {
        int p = j;
        for (int i = j + 1; i < n; ++i)
            if (fabs(lu[i * n + j]) > fabs(lu[p * n + j])) p = i;
        piv[j] = p;
        if (p != j)
            for (int k = 0; k < n; ++k) {
                double t = lu[j * n + k];
                lu[j * n + k] = lu[p * n + k];
                lu[p * n + k] = t;
            }
        if (fabs(lu[j * n + j]) < tiny) lu[j * n + j] = tiny;
        for (int i = j + 1; i < n; ++i) {
            double l = lu[i * n + j] /= lu[j * n + j];
            for (int k = j + 1; k < n; ++k) lu[i * n + k] -= l * lu[j * n + k];
        }
    }
    for (int i = 0; i < n; ++i) x[i] = 1.0 + 0.1 * i; /* no special direction */
    for (int it = 0; it < 2; ++it) { /* exact shift: 2 suffice */
        for (int r = 0; r < nq; ++r) { /* against the vectors found before */
            double c = 0.0;
            for (int i = 0; i < n; ++i) c += q[r * n + i] * x[i];
            for (int i = 0; i < n; ++i) x[i] -= c * q[r * n + i];
        }
        for (int j = 0; j < n; ++j) { /* solve L U y = P x in place */
            double t = x[piv[j]];
            x[piv[j]] = x[j];
            x[j] = t;
            for (int i = j + 1; i < n; ++i) x[i] -= lu[i * n + j] * x[j];
        }
        for (int i = n - 1; i >= 0; --i) {
            for (int k = i + 1; k < n; ++k) x[i] -= lu[i * n + k] * x[k];
            x[i] /= lu[i * n + i];
        }
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += x[i] * x[i];
        s = 1.0 / sqrt(s);
        for (int i = 0; i < n; ++i) x[i] *= s;
    }
    for (int r = 0; r < nq; ++r) { /* once more, then normalise */
        double c = 0.0, s = 0.0;
        for (int i = 0; i < n; ++i) c += q[r * n + i] * x[i];
        for (int i = 0; i < n; ++i) x[i] -= c * q[r * n + i];
        for (int i = 0; i < n; ++i) s += x[i] * x[i];
        s = 1.0 / sqrt(s);
        for (int i = 0; i < n; ++i) x[i] *= s;
    }
}

/* a (n x n, row-major) -> V diag(max(lambda, margin)) V' (step 3, method 0); 0 when an
 * eigenvalue iteration did not converge. */
static int eigen_clip(int n, double *a, double margin) {
    double v[MAXN * MAXN], d[MAXN], e[MAXN], q[MAXN * MAXN], lam[MAXN];
    for (int t = 0; t < n * n; ++t) v[t] = a[t];
    tridiagonal(n, v, d, e);
    if (!ql_values(n, d, e)) return 0;
    int nq = 0;
    for (int r = 0; r < n; ++r) {
        if (!(d[r] < margin)) continue;
        double *x = q + nq * n, rq = 0.0;
        eigenvector(n, a, d[r], q, nq, x);
        for (int i = 0; i < n; ++i) /* Rayleigh quotient x' a x */
            for (int j = 0; j < n; ++j) rq += x[i] * a[i * n + j] * x[j];
        lam[nq++] = rq;
    }
    for (int r = 0; r < nq; ++r) {
        const double *x = q + r * n;
        double c = margin - lam[r];
        if (!(c > 0.0)) continue;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j <= i; ++j) a[i * n + j] += c * x[i] * x[j];
    }
    return 1;
}

/* Modified Cholesky (Gill, Murray and Wright) of the symmetric a (n x n, row-major),
 * overwritten by P' L D L' P = a + E: at step j the remaining diagonal of largest modulus is
 * pivoted to j, c_jj is the Schur-complement diagonal, theta_j the largest |c_ij| below it,
 * d_j = max(|c_jj|, theta_j^2 / beta^2, margin) with beta^2 = max(gamma, xi / nu, eps)
 * (gamma, xi: largest diagonal / off-diagonal modulus, nu = sqrt(n^2 - 1)); the factor L
 * then has |l_ij| sqrt(d_j) <= beta. */
static void modified_cholesky(int n, double *a, double margin) {
    double c[MAXN * MAXN], l[MAXN * MAXN], d[MAXN], gamma = 0.0, xi = 0.0;
    int perm[MAXN];
    for (int i = 0; i < n; ++i) {
        gamma = fmax(gamma, fabs(a[i * n + i]));
        for (int j = 0; j < i; ++j) xi = fmax(xi, fabs(a[i * n + j]));
    }
    const double nu = n > 1 ? sqrt((double)n * n - 1.0) : 1.0;
    const double beta2 = fmax(gamma, fmax(xi / nu, 2.220446049250313e-16));
    for (int t = 0; t < n * n; ++t) {
        c[t] = a[t];
        l[t] = 0.0;
    }
    for (int i = 0; i < n; ++i) perm[i] = i;
    for (int j = 0; j < n; ++j) {
        int q = j;
        for (int i = j + 1; i < n; ++i)
            if (fabs(c[i * n + i]) > fabs(c[q * n + q])) q = i;
        if (q != j) { /* symmetric swap of rows / columns j, q; rows of L done so far */
            for (int k = 0; k < n; ++k) {
                double t = c[j * n + k];
                c[j * n + k] = c[q * n + k];
                c[q * n + k] = t;
            }
            for (int k = 0; k < n; ++k) {
                double t = c[k * n + j];
                c[k * n + j] = c[k * n + q];
                c[k * n + q] = t;
            }
            for (int k = 0; k < j; ++k) {
                double t = l[j * n + k];
                l[j * n + k] = l[q * n + k];
                l[q * n + k] = t;
            }
            int t = perm[j];
            perm[j] = perm[q];
            perm[q] = t;
        }
        double theta = 0.0;
        for (int i = j + 1; i < n; ++i) theta = fmax(theta, fabs(c[i * n + j]));
        const double dj = fmax(fabs(c[j * n + j]), fmax(theta * theta / beta2, margin));
        d[j] = dj;
        l[j * n + j] = 1.0;
        const double inv = 1.0 / dj;
        for (int i = j + 1; i < n; ++i) l[i * n + j] = c[i * n + j] * inv;
        for (int i = j + 1; i < n; ++i) /* Schur complement of the remaining rows */
            for (int k = j + 1; k < n; ++k) c[i * n + k] -= l[i * n + j] * c[k * n + j];
    }
    for (int i = 0; i < n; ++i) /* a[perm i, perm k] = (L D L')_ik */
        for (int k = 0; k <= i; ++k) {
            double s = 0.0;
            for (int t = 0; t <= k; ++t) s += l[i * n + t] * d[t] * l[k * n + t];
            a[perm[i] * n + perm[k]] = s;
            a[perm[k] * n + perm[i]] = s;
        }
}

int sailnmpc_stage_clip(double *buf, const int *src, int stages, int m, double margin,
                        int method) {
    if (m > MAXN || m < 1 || method < 0 || method > 1) return -2;
    for (int t = 0; t < stages * m * m; ++t)
        if (src[t] >= 0 && !isfinite(buf[src[t]])) return -1;
    int changed = 0;
    for (int k = 0; k < stages; ++k) {
        const int *s = src + k * m * m;
        int idx[MAXN], n = 0, touched = 0;
        for (int i = 0; i < m; ++i) {
            if (s[i * m + i] < 0) continue; /* padding row (identity) */
            int coupled = 0;
            for (int j = 0; j < m; ++j)
                if (j != i && s[i * m + j] >= 0 && buf[s[i * m + j]] != 0.0) coupled = 1;
            if (coupled) {
                idx[n++] = i;
            } else if (buf[s[i * m + i]] < margin) {
                buf[s[i * m + i]] = margin;
                touched = 1;
            }
        }
        if (n > 0) {
            double a[MAXN * MAXN];
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) a[i * n + j] = buf[s[idx[i] * m + idx[j]]];
            if (!chol_ok(n, a, margin)) {
                if (method == 1)
                    modified_cholesky(n, a, margin);
                else if (!eigen_clip(n, a, margin))
                    return -3;
                for (int i = 0; i < n; ++i) /* lower triangle written to both copies */
                    for (int j = 0; j <= i; ++j) {
                        buf[s[idx[i] * m + idx[j]]] = a[i * n + j];
                        buf[s[idx[j] * m + idx[i]]] = a[i * n + j];
                    }
                touched = 1;
            }
        }
        changed += touched;
    }
    return changed;
}
