/* units.h - the one place for the speed of light and time <-> length conversions.
 * Inside the renderer, time of flight is carried as optical path length (metres:
 * sum of eta * length); at the film it becomes nanoseconds. */
#ifndef PTPB_CORE_UNITS_H
#define PTPB_CORE_UNITS_H

#define UNITS_C_M_PER_NS 0.299792458 /* speed of light in vacuum, metres per nanosecond */

/* Optical path length (metres) -> time of flight (ns). */
static inline double units_opl_to_ns(double opl_m) { return opl_m / UNITS_C_M_PER_NS; }
/* Time (ns) -> optical path length (metres). */
static inline double units_ns_to_opl(double t_ns) { return t_ns * UNITS_C_M_PER_NS; }
/* Time of flight (ns) of a straight segment of length_m metres in a region of index eta. */
static inline double units_segment_ns(double eta, double length_m) { return eta * length_m / UNITS_C_M_PER_NS; }

#endif
