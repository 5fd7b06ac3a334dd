// Diffusion: seed 000's piecewise isotropic depth diffusion. Sparse disparity (px) and a region map ->
// a dense disparity that never crosses a region border, solved block-wise with the seed's IBS line
// recurrences from a cascadic multigrid start, and optionally a per-pixel confidence (which estimates
// rest on a sample nearby, which the solve only guessed). Memory is claimed at construction; run()
// allocates nothing. The method: docs/method.md, "diffuse".
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct DiffusionConfig {
    bool enabled = true;                   // the stage runs (the pipeline skips it otherwise)
    bool filtering = false;                // false: estimation (known values fixed); true: known values smoothed too
    double data_weight = 1.0;              // filtering mode: weight of a known value against its 4 neighbours
    double abs_err_tol_px = 0.01;          // stop when the largest residual |A u - B| / diag is below this (seed:
                                           // AbsErr <= AbsErrTol; the seed's comparison converges to 0.01). A block's
                                           // sweep change bounds its residual, so this is also the seed's EpsTol.
    int max_iterations = 500;              // passes over the dirty blocks per level (seed: MaxItr)
    int degraded_max_iterations = 40;      // the same on frames the frame budget degrades (app/frame_budget)
    int levels = 4;                        // multigrid levels (1 = none)
    int block_px = 16;                     // side of a block (the working set of one visit)
    double coarse_tolerance_factor = 2.0;  // level k (0 = finest) is solved to abs_err_tol_px * factor^k
    double visit_change_factor = 3.0;      // a block is due again while a visit moves it (or its neighbour's
                                           // border) by more than this times the level's tolerance; only
                                           // the exact residual check decides convergence
    int column_visits = 2;                 // after each full visit of a block (rows, then columns) this many
                                           // visits solve its columns only (half the work)
    double min_disparity_px = 1.0;         // samples under this are unknown (the matcher's search floor: its first
                                           // candidate, 0, never wins, so under 1 px its sub-pixel fit leans on a
                                           // disparity it cannot confirm; such depths lie beyond fx * B / 1 px)
    // Confidence of the dense map. A diffused pixel is supported by the nearest sample of its region
    // (distance along the region). It is guessed (confidence 0) when that sample is farther than
    // support_radius_px, or when its value differs from that sample's by more than support_change_px: the
    // solve has then carried it across a step that the region map, had both pixels been measured, would
    // call a depth edge (regions.depth_jump_px, 1 px).
    double support_radius_px = 32;
    double support_change_px = 1.0;
};

// Its config keys (algo/core/keys.hpp): the section "diffusion" of the app config.
template <class V>
void describe(DiffusionConfig& c, V& v) {
    v("enabled", c.enabled,
      "Run the piecewise isotropic diffusion (seed 000): the filtered disparity made dense inside regions.");
    v("mode", c.filtering, Choices{"estimation|filtering"},
      "estimation: known disparities stay as they are, holes are filled; filtering: known ones are smoothed too "
      "(seed 000's two modes).");
    v("data_weight", c.data_weight, Range{.min = 0.001, .max = 1000}, "",
      "Filtering mode: weight of a known disparity against its 4 neighbours (each weight 1).");
    v("abs_err_tol_px", c.abs_err_tol_px, Range{.min = 1e-6, .max = 10}, "px",
      "Converged when the largest residual |A u - B| / diag is below this (seed 000: AbsErrTol; its solver "
      "comparison converges to 0.01).");
    v("max_iterations", c.max_iterations, Range{.min = 1, .max = 100000}, "",
      "Most passes over the blocks per multigrid level (seed 000: MaxItr); a frame that hits it reports "
      "converged: false.");
    v("degraded_max_iterations", c.degraded_max_iterations, Range{.min = 1, .max = 100000}, "",
      "Most passes per level on frames the frame budget degrades to fewer diffusion iterations (docs/design.md, "
      "\"The frame budget\").");
    v("levels", c.levels, Range{.min = 1, .max = 8}, "",
      "Multigrid levels (1 = none); each halves the size, the coarsest is at least two blocks wide.");
    v("block_px", c.block_px, Range{.min = 4, .max = 256}, "px",
      "Side of the blocks the image is solved in (the working set of one block visit).");
    v("coarse_tolerance_factor", c.coarse_tolerance_factor, Range{.min = 1, .max = 100}, "",
      "Multigrid level k (0 = finest) is solved to abs_err_tol_px times this to the k (a coarse level only "
      "starts the next).");
    v("visit_change_factor", c.visit_change_factor, Range{.min = 0.1, .max = 100}, "",
      "A block is visited again while a visit moves it, or a neighbour's border, by more than this times the "
      "level's tolerance; convergence is still decided by the exact residual (this only orders the work).");
    v("column_visits", c.column_visits, Range{.min = 0, .max = 16}, "",
      "After each full visit of a block (its rows, then its columns) this many visits solve its columns only "
      "(half the work; 0 = every visit full).");
    v("min_disparity_px", c.min_disparity_px, Range{.min = 0, .max = 64}, "px",
      "Filtered disparities under this are no sample (the matcher's search floor: disparity 0 never wins, so "
      "under 1 px its sub-pixel fit leans on a value it cannot confirm; such depths lie beyond fx * baseline / "
      "1 px). Every dense value is a mean of samples, so none is under it either.");
    v("support_radius_px", c.support_radius_px, Range{.min = 1, .max = 1000}, "px",
      "Dense confidence (depth_confidence.png): a diffused pixel farther than this from the nearest sample of "
      "its region (along the region) is guessed, confidence 0; nearer ones fall from 254 next to a sample to 1 "
      "at this distance (255 = a sample).");
    v("support_change_px", c.support_change_px, Range{.min = 0.0625, .max = 64}, "px",
      "Dense confidence: a diffused pixel whose disparity differs from that nearest sample's by more than this "
      "is guessed too (the solve carried it across a step the region map would call a depth edge, as "
      "regions.depth_jump_px); smaller differences lower the confidence in proportion.");
}

struct DiffusionStats {
    int iterations = 0;          // passes over the dirty blocks on the finest level
    double sweeps = 0;           // work on the finest level: block-pixel updates / solved pixels
    double max_residual_px = 0;  // max |A u - B| / diag over the solved pixels (exact, after the solve)
    int solved_pixels = 0;       // pixels with an estimate (joined to a known one within its region)
    int confident_pixels = 0;    // of those, measured or supported (confidence > 0; counted when it is asked for)
    bool converged = false;      // max_residual_px <= abs_err_tol_px
};

class Diffusion {
public:
    static constexpr int kMaxBlock = 256;

    Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena);

    // sparse: CV_32FC1 disparity in px, under min_disparity_px = unknown. regions: CV_16UC1 region ids,
    // 0 = no region (such pixels neither receive nor pass on values). dense: CV_32FC1, 0 where no estimate.
    // confidence (CV_8UC1, optional): 255 = a sample; 1..254 = diffused and supported, 1 + 253 (1 - r / R)
    // (1 - c / C) with r the distance to the nearest sample of its region, c the difference to its value,
    // R = support_radius_px, C = support_change_px; 0 = guessed (r > R or c > C) or no estimate.
    // max_iterations > 0: at most that many passes (the frame budget's lower level), never more than the config's.
    DiffusionStats run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense, cv::Mat* confidence = nullptr,
                       int max_iterations = 0);

    const DiffusionConfig& config() const { return cfg_; }

private:
    int pass_limit_ = 0;  // this run's most passes per level
    // One multigrid level. Its images are stored with a one-pixel frame of empty pixels (no region,
    // no couplings, value 0) so that the 4 neighbours of every pixel exist: pixel (x, y) is at
    // (y + 1) * stride + x + 1.
    struct Level {
        int width = 0, height = 0, stride = 0;
        float* known = nullptr;  // known value, <= 0 none
        std::uint16_t* region = nullptr;
        float* value = nullptr;  // current solution
        // The matrix, set up once per run (the seed's InitializeMatrixComputation): per pixel its
        // couplings (bits), the right-hand side's data term, and the pivots G of the line recurrences of
        // the row and of the column systems, restarted at block borders. The recurrences' other factors
        // follow from G and the couplings (Q = -G c, G a), so they are not stored.
        std::uint8_t* links = nullptr;  // kLeft | kRight | kUp | kDown | kFree
        float* data = nullptr;          // not free: the value; free: the data term of B (w * known, filtering)
        float* g_row = nullptr;
        float* g_col = nullptr;
        float* inv_diag = nullptr;  // free: 1 / the diagonal (for the residual); not free: 1
        int blocks_x = 0, blocks_y = 0;
        std::uint8_t* dirty = nullptr;     // per block
        std::uint8_t* has_free = nullptr;  // per block: 1 if any of its pixels is free (else never visited)
        int at(int x, int y) const { return (y + 1) * stride + x + 1; }
    };
    struct Block {
        int x0, y0, x1, y1;
    };
    struct Change {
        float all = 0, top = 0, bottom = 0, left = 0, right = 0;
    };
    Block block(const Level& l, int index) const;
    void clear_frame(Level& l);
    void setup(Level& l);
    Change visit(Level& l, const Block& b, bool rows);
    void rows_scalar(Level& l, const Block& b);  // the row half of a visit
    void rows_simd(Level& l, const Block& b);    // the same, 4 rows at once (block sides multiples of 4 and 8)
    float residual(const Level& l, const Block& b) const;
    void restrict_level(const Level& fine, Level& coarse);
    void prolong(const Level& coarse, Level& fine);
    void solve_level(Level& l, float tol, DiffusionStats* stats);
    int support(cv::Mat& confidence);  // after a run: the confidence map; returns its pixels > 0

    DiffusionConfig cfg_;
    Level levels_[8];
    int level_count_ = 1;
    // The components of a level's region map, as runs of one region along a row joined by union-find
    // (sized for the finest level: a row has at most width runs).
    std::int32_t* row_runs_ = nullptr;  // first run of each row, and the end (height + 1)
    std::int32_t* run_x0_ = nullptr;    // first pixel of a run
    std::int32_t* run_x1_ = nullptr;    // one past its last pixel
    std::uint16_t* run_region_ = nullptr;
    std::int32_t* run_parent_ = nullptr;  // union-find; the root is the component's smallest run
    float* run_known_ = nullptr;          // known pixels of the run (of the component at its root)
    float* run_sum_ = nullptr;            // their sum
    float* row_start_ = nullptr;          // one row: the start value of each pixel's component (0: none)
    float* support_d_ = nullptr;          // one row: support()'s nearest of the row before, and its value
    float* support_v_ = nullptr;
    // Per block of the level being solved: its residual needs a new check (it or a neighbour moved),
    // and its last checked residual.
    std::uint8_t* stale_ = nullptr;
    std::uint8_t* visits_ = nullptr;  // per block: visits on the current level, modulo 1 + column_visits
    float* block_residual_ = nullptr;
    // One block's working set (block_px x block_px each): its values before the visit, and the factors
    // of the line recurrences with the fringes folded in (M = A + B M_prev, X = M + C X_next).
    float* block_before_ = nullptr;
    float* block_a_ = nullptr;
    float* block_b_ = nullptr;
    float* block_c_ = nullptr;
    float* zero_line_ = nullptr;  // block_px zeros: M above a block's first row, X below its last
};

}  // namespace roomsense::algo
