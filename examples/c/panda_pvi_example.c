/* The PVI QP from C: a unit mass per axis, 0.1 s steps, 10 cm off the
 * origin along x, and a half-space row x <= 0.05 at every stage (the
 * README's Rust example, through the C API).
 *
 *   cargo run --release -p pvi-codegen -- generate generated/specs/panda_pvi.toml --c-api target/c-api/panda_pvi
 *   cargo build --release --manifest-path target/c-api/panda_pvi/Cargo.toml
 *   cc -std=c99 -O2 -I target/c-api/panda_pvi/include examples/c/panda_pvi_example.c \
 *      target/c-api/panda_pvi/target/release/libpanda_pvi.a -o target/c-api/example
 *   ./target/c-api/example
 */
#include <stdio.h>
#include <stdlib.h>
#include "panda_pvi.h"

int main(void) {
    /* the caller's memory: static here, so nothing allocates at all */
    static _Alignas(16) unsigned char memory[64 * 1024];
    if (panda_pvi_solver_bytes() > sizeof memory || panda_pvi_solver_align() > 16) {
        fprintf(stderr, "the solver needs %zu bytes aligned to %zu\n",
                panda_pvi_solver_bytes(), panda_pvi_solver_align());
        return 1;
    }
    panda_pvi_solver *solver = panda_pvi_solver_init(memory);
    panda_pvi_params p;
    panda_pvi_solution s;
    const double dt = 0.1;
    panda_pvi_params_default(&p);
    for (int i = 0; i < 3; i++) {
        p.phi[i][i] = 1.0;
        p.phi[i][3 + i] = dt;
        p.phi[3 + i][3 + i] = 1.0;
        p.gamma[i][i] = 0.5 * dt * dt;
        p.gamma[3 + i][i] = dt;
    }
    p.x0[0] = 0.1;
    p.a[0][0] = 1.0;
    for (int j = 0; j < PANDA_PVI_N; j++) {
        p.b[j][0] = 0.05;
    }
    /* runtime settings: checked, never clamped */
    if (panda_pvi_set_settings(solver, 0, 1e-9) != PANDA_PVI_SETTINGS_BAD_MAX_ITERATIONS
        || panda_pvi_set_settings(solver, 50, 1e-8) != PANDA_PVI_SETTINGS_OK) {
        fprintf(stderr, "settings not checked\n");
        return 1;
    }
    int32_t status = panda_pvi_solve(solver, &p, &s);
    if (status != PANDA_PVI_SOLVED) {
        fprintf(stderr, "status %d\n", (int)status);
        return 1;
    }
    /* the next period: x_0 moved a little, the active set kept (stages 0) */
    p.x0[0] += 0.001;
    status = panda_pvi_solve_warm(solver, &p, &s, 0);
    if (status != PANDA_PVI_SOLVED) {
        fprintf(stderr, "warm status %d\n", (int)status);
        return 1;
    }
    printf("solved in %d iterations; u_0 = [%.6f, %.6f, %.6f]; x_1 = %.6f (row: x <= 0.05); objective %.6f\n",
           (int)s.info.iterations, s.u[0][0], s.u[0][1], s.u[0][2], s.x[0][0], s.objective);
    return 0;
}
