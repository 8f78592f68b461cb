/* limits.h - the bounds the scene loader puts on input values so that the renderer's
 * arithmetic stays finite and every float -> int conversion is defined (docs/hardening.md,
 * "Input validation", lists each bound and why). The public ones (threads, exposure) are
 * in include/ptpb.h. */
#ifndef PTPB_CORE_LIMITS_H
#define PTPB_CORE_LIMITS_H

/* Scene files are read up to this size (64 MiB); larger ones, and non-regular files
 * that deliver more, are refused. */
#define LIMIT_SCENE_FILE_BYTES ((size_t)64 << 20)

/* Scattering, absorption and extinction coefficients after "density", per metre: at most
 * 1e9 (a mean free path of 1 nm). Larger ones overflow sigma * distance products. */
#define LIMIT_COEFF_PER_M 1e9

/* Emitted radiance (W sr^-1 m^-2), intensity (W/sr) and power (W) per channel: at most
 * 1e15, so that a deposit stays far below float32's 3.4e38. */
#define LIMIT_EMISSION 1e15

/* Every time of the scene in ns (transient.t_min / t_max, emission_profile.t0 / fwhm,
 * delay.mean_ns): |t| <= 1e9 ns (one second of flight, 3e8 m). */
#define LIMIT_TIME_NS 1e9

/* The width of a time bin, (t_max - t_min) / bins: at least 1e-9 ns (an attosecond); the
 * frames divide by it. */
#define LIMIT_BIN_NS_MIN 1e-9

/* World coordinates and distances a ray may carry into Embree (its ray.valid() bound is
 * 1.8e18 in float); a ray beyond misses everything. */
#define LIMIT_COORD_M 1e17

#endif
