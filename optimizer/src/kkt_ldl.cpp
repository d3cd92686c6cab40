// A sparse LDL^T solver for Ipopt's KKT systems, behind Ipopt 3.11's Pardiso interface.
//
// Why: Debian's Ipopt 3.11.9 has MUMPS only, and its one plug-in point for another linear solver
// is the loader that takes "Pardiso" from a shared library at run time (PardisoLoader.h). On the
// wire rigs' banded KKT systems MUMPS's per-call overhead was half of the solve time
// (docs/design/kkt-ldl.md). This library defines the two entry points the loader looks up,
// pardisoinit and pardiso, with their old (Pardiso 3, MKL) argument lists, on SuiteSparse's AMD
// ordering and LDL factorisation. ipopt_schedule.cpp hands it to the loader and selects it.
//
// The factorisation does not pivot, so the order must not meet a zero pivot: rows whose diagonal
// is not positive at the first factorisation (the multipliers, 0 or -delta_c) wait in AMD's order
// until all their variables (positive diagonal: the barrier terms) are eliminated. The inertia Ipopt asks for is counted from the signs of D
// (Sylvester's law). A pivot below kTinyPivot times its column's largest entry is reported as
// singular (Pardiso's error -4): Ipopt then perturbs the system (delta_w, delta_c) as it does for
// MUMPS. Ipopt's residual test (iterative refinement) catches an inaccurate solve, and where a
// solve fails all the same ipopt_schedule.cpp solves the NLP again with MUMPS.
//
// Matrix (Pardiso mtype -2, real symmetric indefinite): upper triangle row by row, one-based
// (ia, ja), every diagonal entry stored.
#include <smactl/optimizer/kkt_ldl.hpp>

extern "C" {
#include <amd.h>
#include <ldl.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

namespace {

constexpr double kTinyPivot = 1e-14;

const bool g_report = std::getenv("SMACTL_KKT_LDL_REPORT") != nullptr;  // sizes on stderr
int g_failures_to_inject = 0;  // smactl_kkt_ldl_inject_failures(): tests of the MUMPS fallback
int g_failures = 0;            // factorisations that returned an error (smactl_kkt_ldl_failures)

struct Factor {
  int n = 0;
  std::vector<int> Ap, Ai;           // full symmetric pattern, compressed columns, zero-based
  std::vector<int> from_upper;       // Ai position -> index into Ipopt's value array
  std::vector<double> Ax;
  std::vector<int> P, Pinv;          // elimination order
  std::vector<int> Lp, Parent, Lnz, Flag, Li, Pattern;
  std::vector<double> Lx, D, Y, work;
  bool analysed = false, factorised = false;
};

// Phase 11: the full pattern and the ordering (values are needed for the primal/multiplier split).
int analyse(Factor& f, int n, const double* a, const int* ia, const int* ja) {
  f.n = n;
  std::vector<int> count(n, 0);
  for (int i = 0; i < n; ++i) {
    for (int p = ia[i] - 1; p < ia[i + 1] - 1; ++p) {
      const int j = ja[p] - 1;
      if (j < i || j >= n) return -1;  // not upper triangular
      ++count[j];
      if (j != i) ++count[i];
    }
  }
  f.Ap.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) f.Ap[j + 1] = f.Ap[j] + count[j];
  const int nnz = f.Ap[n];
  f.Ai.assign(nnz, 0);
  f.from_upper.assign(nnz, 0);
  std::vector<int> next(f.Ap.begin(), f.Ap.end() - 1);
  std::vector<double> diag(n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int p = ia[i] - 1; p < ia[i + 1] - 1; ++p) {
      const int j = ja[p] - 1;
      f.Ai[next[j]] = i;
      f.from_upper[next[j]++] = p;
      if (j != i) {
        f.Ai[next[i]] = j;
        f.from_upper[next[i]++] = p;
      } else {
        diag[i] = a[p];
      }
    }
  }
  // AMD's order, with every row whose diagonal is not positive (a multiplier: 0 or -delta_c)
  // held back until all its neighbours with a positive diagonal (its variables) are eliminated.
  // Then every leading block of the reordered matrix is a KKT matrix of its own (the multipliers
  // in it constrain only variables in it), nonsingular where H is positive definite and J has
  // full rank: no zero pivot. Releasing a multiplier after the first of its variables is not
  // enough: that variable may be fixed by another multiplier already (KktLdl tests).
  std::vector<int> amd_perm(n);
  double control[AMD_CONTROL], info[AMD_INFO];
  amd_defaults(control);
  if (amd_order(n, f.Ap.data(), f.Ai.data(), amd_perm.data(), control, info) < AMD_OK) return -2;
  std::vector<char> needs_neighbours(n), held(n, 0), placed(n, 0);
  for (int i = 0; i < n; ++i) needs_neighbours[i] = !(diag[i] > 0);
  std::vector<int> waiting_for(n, 0);  // a held-back row's positive neighbours not yet eliminated
  for (int v = 0; v < n; ++v) {
    if (!needs_neighbours[v]) continue;
    for (int p = f.Ap[v]; p < f.Ap[v + 1]; ++p) waiting_for[v] += f.Ai[p] != v && !needs_neighbours[f.Ai[p]];
  }
  f.P.clear();
  f.P.reserve(n);
  const auto place = [&](int v) {
    f.P.push_back(v);
    placed[v] = 1;
  };
  for (int v : amd_perm) {
    if (placed[v]) continue;
    if (needs_neighbours[v] && waiting_for[v] > 0) {
      held[v] = 1;
      continue;
    }
    place(v);
    if (needs_neighbours[v]) continue;
    for (int p = f.Ap[v]; p < f.Ap[v + 1]; ++p) {  // release what waited for v last
      const int w = f.Ai[p];
      if (needs_neighbours[w] && !placed[w] && --waiting_for[w] == 0 && held[w]) place(w);
    }
  }
  for (int v : amd_perm) {  // rows without a positive neighbour (none in a KKT system) go last
    if (!placed[v]) place(v);
  }
  f.Pinv.assign(n, 0);  // ldl_symbolic fills it from P
  f.Lp.assign(n + 1, 0);
  f.Parent.assign(n, 0);
  f.Lnz.assign(n, 0);
  f.Flag.assign(n, 0);
  ldl_symbolic(n, f.Ap.data(), f.Ai.data(), f.Lp.data(), f.Parent.data(), f.Lnz.data(), f.Flag.data(), f.P.data(),
               f.Pinv.data());
  if (g_report) {
    int held_back = 0;
    for (char c : needs_neighbours) held_back += c;
    std::fprintf(stderr, "kkt_ldl: n %d (%d without a positive diagonal), nnz(A) %d, nnz(L) %d\n", n, held_back,
                 nnz, f.Lp[n]);
  }
  f.Li.assign(std::max(1, f.Lp[n]), 0);
  f.Lx.assign(std::max(1, f.Lp[n]), 0.0);
  f.D.assign(n, 0.0);
  f.Y.assign(n, 0.0);
  f.Pattern.assign(n, 0);
  f.Ax.assign(nnz, 0.0);
  f.analysed = true;
  return 0;
}

// Phase 22: the numeric factorisation; the inertia into iparm[21] (positive) and iparm[22] (negative).
int factorise(Factor& f, const double* a, int* iparm) {
  const int n = f.n;
  for (std::size_t p = 0; p < f.Ax.size(); ++p) f.Ax[p] = a[f.from_upper[p]];
  const int done = ldl_numeric(n, f.Ap.data(), f.Ai.data(), f.Ax.data(), f.Lp.data(), f.Parent.data(), f.Lnz.data(),
                               f.Li.data(), f.Lx.data(), f.D.data(), f.Y.data(), f.Pattern.data(), f.Flag.data(),
                               f.P.data(), f.Pinv.data());
  if (done != n) {
    if (g_report) std::fprintf(stderr, "kkt_ldl: zero pivot %d of %d\n", done, n);
    return -4;
  }
  // a pivot tiny against the largest entry of its column of A: singular for Ipopt
  int positive = 0, negative = 0;
  for (int k = 0; k < n; ++k) {
    const int col = f.P[k];
    double scale = 0;
    for (int p = f.Ap[col]; p < f.Ap[col + 1]; ++p) scale = std::max(scale, std::abs(f.Ax[p]));
    if (!(std::abs(f.D[k]) > kTinyPivot * scale)) {
      if (g_report) std::fprintf(stderr, "kkt_ldl: tiny pivot %g at %d of %d\n", f.D[k], k, n);
      return -4;
    }
    if (f.D[k] > 0) ++positive; else ++negative;
  }
  iparm[21] = positive;
  iparm[22] = negative;
  iparm[13] = 0;  // no perturbed pivots
  return 0;
}

// Phase 33: solve for nrhs right-hand sides in b (overwritten, iparm[5] = 1) or into x.
void solve(Factor& f, int nrhs, double* b, double* x, bool overwrite) {
  const int n = f.n;
  f.work.resize(n);
  for (int r = 0; r < nrhs; ++r) {
    double* rhs = b + static_cast<std::size_t>(r) * n;
    double* out = overwrite ? rhs : x + static_cast<std::size_t>(r) * n;
    ldl_perm(n, f.work.data(), rhs, f.P.data());
    ldl_lsolve(n, f.work.data(), f.Lp.data(), f.Li.data(), f.Lx.data());
    ldl_dsolve(n, f.work.data(), f.D.data());
    ldl_ltsolve(n, f.work.data(), f.Lp.data(), f.Li.data(), f.Lx.data());
    ldl_permt(n, out, f.work.data(), f.P.data());
  }
}

}  // namespace

extern "C" {

// Only the names without Fortran's underscore are defined: libipopt's own pardiso_ and
// pardisoinit_ are the loader's dispatchers, which these must not interpose.

// PT is 64 opaque pointers, the first ours (a Factor).
void pardisoinit(void* pt, const int* /*mtype*/, int* iparm) {
  std::memset(pt, 0, 64 * sizeof(void*));
  for (int i = 0; i < 64; ++i) iparm[i] = 0;
}

void pardiso(void** pt, const int* /*maxfct*/, const int* /*mnum*/, const int* mtype, const int* phase, const int* n,
             const double* a, const int* ia, const int* ja, const int* /*perm*/, const int* nrhs, int* iparm,
             const int* /*msglvl*/, double* b, double* x, int* error) {
  *error = 0;
  Factor* f = static_cast<Factor*>(pt[0]);
  const int ph = *phase;
  if (ph < 0) {  // release
    delete f;
    pt[0] = nullptr;
    return;
  }
  if (*mtype != -2) {
    *error = -3;  // only real symmetric indefinite
    return;
  }
  try {
    if (f == nullptr) {
      f = new Factor;
      pt[0] = f;
    }
    if (ph == 11 || ph == 12 || ph == 13) {
      f->analysed = f->factorised = false;
      if (analyse(*f, *n, a, ia, ja) != 0) *error = -1;
    }
    if (*error == 0 && (ph == 12 || ph == 13 || ph == 22 || ph == 23)) {
      f->factorised = false;
      if (g_failures_to_inject > 0) {
        --g_failures_to_inject;
        *error = -1;
      } else if (!f->analysed && analyse(*f, *n, a, ia, ja) != 0) {
        *error = -1;
      } else {
        *error = factorise(*f, a, iparm);
        f->factorised = *error == 0;
      }
    }
    if (*error == 0 && (ph == 13 || ph == 23 || ph == 33)) {
      if (f->factorised) {
        solve(*f, *nrhs, b, x, iparm[5] == 1);
        iparm[6] = 0;  // no refinement steps
      } else {
        *error = -1;  // nothing to solve with
      }
    }
  } catch (const std::bad_alloc&) {
    *error = -2;
  } catch (...) {  // nothing may cross into Ipopt's C loader
    *error = -1;
  }
  if (*error != 0 && ph != 33) ++g_failures;  // analysis or factorisation
}

int smactl_kkt_ldl_marker() { return 1; }

void smactl_kkt_ldl_inject_failures(int count) { g_failures_to_inject = count; }

int smactl_kkt_ldl_failures() { return g_failures; }

}  // extern "C"
