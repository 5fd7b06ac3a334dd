// Diffusion: seed 000's piecewise isotropic depth diffusion. Sparse disparity -> dense disparity by
// heat diffusion that never crosses a region border: c_ij = 1 between 4-neighbours of one region,
// 0 across borders. The steady state is the sparse system A u = B (block-tridiagonal with fringes
// in row order), solved row by row with the tridiagonal recurrences of the seed's IBS adaptation
// (line Gauss-Seidel: each row exact, the rows above and below as the fringes), started from a
// coarse-to-fine (cascadic multigrid) solution.
#pragma once

#include "algo/arena.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct DiffusionConfig {
    bool filtering = false;      // false: estimation (known values fixed); true: known values smoothed too
    double data_weight = 1.0;    // filtering mode: weight of a known value against its neighbours
    double eps_tol_px = 1e-4;    // stop when no value moves more than this in a sweep (seed: CurrEps <= EpsTol)
    double abs_err_tol_px = 0.01;  // ... or the largest residual is below this (seed: AbsErr <= AbsErrTol; the
                                   // seed's comparison converges to 0.01)
    int max_iterations = 200;    // sweeps per level (seed: MaxItr)
    int levels = 4;              // multigrid levels (1 = none)
};

struct DiffusionStats {
    int iterations = 0;          // sweeps on the finest level
    double max_change_px = 0;    // of the last sweep
    double max_residual_px = 0;  // max |A u - B| / diag over the solved pixels
    int solved_pixels = 0;       // pixels with an estimate (reachable from a known one within its region)
};

class Diffusion {
public:
    Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena);

    // sparse: CV_32FC1 disparity in px, <= 0 = unknown. regions: CV_16UC1 region ids, 0 = no region
    // (such pixels neither receive nor pass on values). dense: CV_32FC1, 0 where no estimate.
    DiffusionStats run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense);

private:
    struct Level {
        cv::Size size;
        cv::Mat known;    // CV_32FC1 known value, <= 0 none
        cv::Mat region;   // CV_16UC1
        cv::Mat value;    // CV_32FC1 current solution
        cv::Mat active;   // CV_8UC1: 1 = has an estimate
        // The matrix, set up once per run (the seed's InitializeMatrixComputation): per pixel the
        // couplings to its 4 neighbours (bits), the right-hand side's data term, and the line
        // recurrences G and Q of the row and of the column tridiagonal systems.
        cv::Mat links;    // CV_8UC1: kLeft | kRight | kUp | kDown | kFixed | kFree
        cv::Mat data;     // CV_32FC1: the fixed value, or w * known in filtering mode
        cv::Mat g_row, q_row, g_col, q_col;  // CV_32FC1
    };
    void prepare(Level& l);
    int sweep(Level& l, bool rows, double& max_change);
    double residual(const Level& l) const;
    void reachable(Level& l);
    void restrict_level(const Level& fine, Level& coarse);
    void prolong(const Level& coarse, Level& fine);
    void solve_level(Level& l, DiffusionStats* stats);

    DiffusionConfig cfg_;
    Level levels_[8];
    int level_count_ = 1;
    float* line_m_ = nullptr;  // forward substitution (M) of one row
    cv::Mat column_m_;         // CV_32FC1: forward substitution of all columns at once
    std::int32_t* queue_ = nullptr;
};

}  // namespace roomsense::algo
