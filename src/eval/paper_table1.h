// The paper's Table I (Hess & Ljungbergh, arXiv 2104.06014): its DDPG agent
// on its 10 test tracks, per track and the average row. Used by the report
// (side by side with a run's results) and by training's "table1" validation
// score (each column relative to the paper's average).
#pragma once

#include <vector>

namespace pf {

// avg cte [m], max cte [m], avg |dv| [m/s], max |dv| [m/s], % of path.
struct PaperRow {
  double avg_cte, max_cte, avg_dv, max_dv, pct;
};
const std::vector<PaperRow>& PaperTable1();
PaperRow PaperTable1Average();

}  // namespace pf
