#pragma once
// The sparse LDL^T solver Ipopt uses on the wire rigs' KKT systems (optimizer/src/kkt_ldl.cpp,
// docs/design/kkt-ldl.md), behind Ipopt 3.11's Pardiso interface: the library libpardiso.so that
// Ipopt's loader opens. ipopt_schedule selects it; these declarations are for its tests.
extern "C" {
/// Pardiso's pardisoinit, old argument list: clears the 64 handle pointers `pt` and `iparm`.
void pardisoinit(void* pt, const int* mtype, int* iparm);
/// Pardiso's pardiso, old argument list (no dparm). mtype must be -2 (real symmetric indefinite);
/// the matrix is its upper triangle by rows, one-based (ia[n + 1], ja), every diagonal stored.
/// Phases: 11 analysis, 22 factorisation (inertia: iparm[21] positive, iparm[22] negative
/// eigenvalues), 33 solve (iparm[5] = 1: the solutions overwrite b, else they go to x), 12, 13,
/// 23 their combinations, -1 release. error: 0, -1 bad input (or a solve before a successful
/// factorisation), -2 memory, -3 mtype, -4 singular.
void pardiso(void** pt, const int* maxfct, const int* mnum, const int* mtype, const int* phase, const int* n,
             const double* a, const int* ia, const int* ja, const int* perm, const int* nrhs, int* iparm,
             const int* msglvl, double* b, double* x, int* error);
/// Returns 1; its address locates the library's file (dladdr).
int smactl_kkt_ldl_marker();
/// Tests: the next `count` factorisations fail with error -1, as a broken solver's would.
void smactl_kkt_ldl_inject_failures(int count);
/// How many analyses or factorisations have returned an error (-1, -2, -4) in this process.
int smactl_kkt_ldl_failures();
}
