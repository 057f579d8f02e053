// The ensemble summary in HDF5 (an ensemble file's /summary) and as a terminal table.
//
// Layout under the summary group (all numbers float64 unless marked int64; NaN is stored as is):
//   attributes   runs, failed_runs, left_out_runs, point_count (int64); cpu_seconds,
//                kept_cpu_seconds;
//                aspect_fit_valid (int64 0/1), aspect_fit_K_mu_w, aspect_fit_K_mu_w_stderr,
//                aspect_fit_points, aspect_fit_weighted (0/1), aspect_fit_points_without_error
//                (int64)
//   points/PPPP  one group per point, PPPP = point id with at least 4 digits
//     attributes  point, runs, ok_runs, failed_runs, cracks_total, stable_cracks,
//                 stable_below_half, lasting_cracks, lasting_below_half, cracks_without_height,
//                 stable_without_height, lasting_without_height, psd_runs, psd_alpha_valid (0/1)
//                 (int64); label (string);
//                 gamma_mean, gamma_stderr, K_mu_w_mean, K_mu_w_stderr, S0_mean,
//                 fraction_stable_below_half, psd_alpha, psd_alpha_stderr,
//                 psd_alpha_jackknife_stderr, psd_fit_f_min, psd_fit_f_max
//                 (psd_alpha_jackknife_stderr is newer than the rest: a file without it reads
//                 NaN there)
//     datasets    histogram_edges [bins+1]; first_crack_counts, stable_crack_counts,
//                 lasting_crack_counts [bins] (int64); first_crack_density,
//                 stable_crack_density, lasting_crack_density [bins];
//                 psd_frequency, psd_mean, psd_stderr [bins of the spectrum, 0 if no spectrum];
//                 cumulative_cpu_seconds, gamma_stderr_history [runs with gamma - 1, or 0]
//   table        [points x 12] one row per point, columns named by its string attribute
//                `columns`: point,runs,ok,failed,gamma_mean,gamma_stderr,K_mu_w_mean,
//                K_mu_w_stderr,S0_mean,cracks_total,fraction_stable_below_half,psd_alpha
// Field meanings are those of PointSummary / EnsembleSummary (ensemble_summary.hpp).
#pragma once

#include <string>

#include "fallens/ensemble_summary.hpp"
#include "fallens/h5_file.hpp"

namespace fallens {

// Writes s into summary_group, which should be empty. Throws h5::Error on any HDF5 failure.
void write_summary(h5::Group& summary_group, const EnsembleSummary& s);
// The inverse of write_summary (the table is derived data and is not read back); points come
// back in ascending id.
EnsembleSummary read_summary(const h5::Group& summary_group);

// One screen of text: a row per point (label, ok/total runs, Gamma +- err, K mu_w +- err,
// stable cracks below h0/2 out of those with a height, PSD slope alpha +- its jackknife error,
// or the fit's where there is none), a line for each point with cracks without a height, then
// the aspect-ratio fit, the error of Gamma against CPU time and both errors of alpha per
// point, and the totals.
std::string format_summary(const EnsembleSummary& s);

}  // namespace fallens
