/* The test driver of a generated C API (tests/c_api.rs): parameter sets as
 * whitespace-separated doubles on standard input, in the order of the
 * params struct's fields (every entry a double); for each, one line out:
 * status, iterations, objective, then the solution's arrays (u, x, y, ...)
 * in the struct's order. With arguments `MAX_ITERATIONS TOLERANCE`, the
 * solver's settings are set first; with a third, `warm`, each solve is
 * warm (the last solve's active set, shifted one stage).
 * Build with -DPVI_NAME=<name> -DPVI_HEADER='"<name>.h"'. */
#include <stdio.h>
#include <stdlib.h>
#include <stddef.h>
#include PVI_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define API(suffix) CAT(PVI_NAME, suffix)

int main(int argc, char **argv) {
    void *memory = aligned_alloc(API(_solver_align)(),
                                 (API(_solver_bytes)() + API(_solver_align)() - 1) / API(_solver_align)() * API(_solver_align)());
    API(_solver) *solver = API(_solver_init)(memory);
    API(_params) params;
    API(_solution) solution;
    const size_t entries = sizeof params / sizeof(double);
    const size_t arrays = offsetof(API(_solution), objective) / sizeof(double);
    if (solver == NULL) {
        fprintf(stderr, "solver_init refused the memory\n");
        return 1;
    }
    int warm = argc > 3 && argv[3][0] == 'w';
    if (argc > 2) {
        int32_t refused = API(_set_settings)(solver, (uint32_t)strtoul(argv[1], NULL, 10), strtod(argv[2], NULL));
        if (refused != 0) {
            fprintf(stderr, "set_settings refused setting %d\n", (int)refused);
            return 2;
        }
    }
    for (;;) {
        double *p = (double *)&params;
        size_t i;
        for (i = 0; i < entries; i++) {
            if (scanf("%lf", &p[i]) != 1) {
                break;
            }
        }
        if (i < entries) {
            break;
        }
        int32_t status = warm ? API(_solve_warm)(solver, &params, &solution, 1)
                              : API(_solve)(solver, &params, &solution);
        printf("%d %d %.17g", (int)status, (int)solution.info.iterations, solution.objective);
        for (i = 0; i < arrays; i++) {
            printf(" %.17g", ((const double *)&solution)[i]);
        }
        printf("\n");
    }
    free(memory);
    return 0;
}
