/* torch's RMSprop update (no momentum, not centered, no weight decay) in one pass over memory.
 *
 * torch's eager update is six element-wise kernels, each a pass over the parameters, gradients,
 * square averages or denominators; for the paper's 150,466-weight network those passes are most of
 * the update's time. This loop does each element's arithmetic in blocks that stay in the core's
 * cache, in the order and with the roundings of torch's CPU kernels:
 *
 *   square_avg.mul_(alpha)                    v * alpha
 *   .addcmul_(grad, grad, value=1 - alpha)    fma((1 - alpha) * g, g, v * alpha)  (torch's fused form)
 *   clamp_min(square_avg, floor)              max(v, floor), NaN kept (or v where clamp is 0)
 *   .sqrt_()                                  the square root torch takes: ``vsqrt`` where given
 *                                             (torch's own MKL routine, called as torch calls it, on
 *                                             the same blocks of 2048), else sqrtf
 *   .add_(eps)                                + eps
 *   param.addcdiv_(grad, denominator, -lr)    p + (-lr * g) / denominator
 *
 * Compiled with -ffp-contract=off, so that no other multiply-add is fused; custom_policies.native
 * checks the results against torch's kernels before it uses them.
 */
#include <math.h>
#include <stddef.h>

#define BLOCK 2048 /* torch's unary float kernels call their vector routine on 8 KB at a time */

typedef void (*vsqrt_fn)(int n, const float *in, float *out, long long mode);

void rmsprop_update(float *restrict param, const float *restrict grad, float *restrict square_avg,
                    ptrdiff_t n, float alpha, float one_minus_alpha, float eps, float neg_lr,
                    float floor, int clamp, vsqrt_fn vsqrt, long long mode) {
    float root[BLOCK];
    for (ptrdiff_t start = 0; start < n; start += BLOCK) {
        ptrdiff_t size = n - start < BLOCK ? n - start : BLOCK;
        const float *g = grad + start;
        float *v = square_avg + start, *p = param + start;
        for (ptrdiff_t i = 0; i < size; i++) {
            float s = fmaf(one_minus_alpha * g[i], g[i], v[i] * alpha);
            v[i] = s;
            root[i] = clamp && s < floor ? floor : s;
        }
        if (vsqrt) {
            vsqrt((int)size, root, root, mode);
        } else {
            for (ptrdiff_t i = 0; i < size; i++) root[i] = sqrtf(root[i]);
        }
        for (ptrdiff_t i = 0; i < size; i++) p[i] = p[i] + (neg_lr * g[i]) / (root[i] + eps);
    }
}
