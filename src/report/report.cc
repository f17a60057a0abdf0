#include "clutterpick/report/report.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "clutterpick/core/files.h"
#include "clutterpick/eval/episode_json.h"
#include "clutterpick/eval/study.h"
#include "clutterpick/report/top_down_picture.h"

namespace clutterpick::report {

namespace fs = std::filesystem;
using eval::EpisodeResult;
using eval::EpisodeStep;
using eval::RoundDecimals;
using nlohmann::ordered_json;

namespace {

// Wilson's score interval at 95%.
std::pair<double, double> WilsonInterval(int successes, int n) {
  if (n == 0) return {0.0, 0.0};
  constexpr double z = 1.959964;
  const double p = static_cast<double>(successes) / n;
  const double denominator = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

// Mean and the half-width of its 95% normal interval (0 with fewer than two values).
std::pair<double, double> MeanInterval(const std::vector<double>& values) {
  if (values.empty()) return {0.0, 0.0};
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / values.size();
  if (values.size() < 2) return {mean, 0.0};
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  const double sd = std::sqrt(squares / (values.size() - 1));
  return {mean, 1.959964 * sd / std::sqrt(static_cast<double>(values.size()))};
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t b0 = static_cast<unsigned char>(bytes[i]);
    const uint32_t b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const uint32_t b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const uint32_t word = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(word >> 18) & 63];
    out += kAlphabet[(word >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(word >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[word & 63] : '=';
  }
  return out;
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string ImageTag(const std::string& png, const std::string& alt) {
  return fmt::format("<img alt=\"{}\" src=\"data:image/png;base64,{}\">", Escape(alt), Base64(png));
}

const std::vector<std::string> kSuiteOrder = {"patterns", "Scene A", "Scene B", "slide suite",
                                              "random piles"};
const std::vector<std::string> kMethodOrder = {"proposed", "single-arm", "simple", "simple-target"};

int OrderOf(const std::vector<std::string>& order, const std::string& name) {
  const auto it = std::find(order.begin(), order.end(), name);
  return it == order.end() ? static_cast<int>(order.size()) : static_cast<int>(it - order.begin());
}

// "mean ± half-width", or a dash when no episode succeeded (there is nothing to average).
std::string MeanText(const MethodSummary& s, double mean, double ci, int decimals) {
  if (s.successes == 0) return "–";
  return fmt::format("{:.{}f} ± {:.{}f}", mean, decimals, ci, decimals);
}

}  // namespace

std::vector<MethodSummary> Summarise(const std::vector<EpisodeResult>& episodes) {
  std::map<std::pair<std::string, std::string>, std::vector<const EpisodeResult*>> groups;
  for (const EpisodeResult& e : episodes) groups[{eval::SuiteOfEpisode(e), e.method}].push_back(&e);
  std::vector<MethodSummary> out;
  for (const auto& [key, members] : groups) {
    MethodSummary s;
    s.suite = key.first;
    s.method = key.second;
    std::vector<double> steps, moving;
    for (const EpisodeResult* e : members) {
      ++s.episodes;
      if (e->success) {
        ++s.successes;
        s.clean += eval::CleanSuccess(*e);
        s.held_slide += eval::HeldASlide(*e);
        steps.push_back(e->action_steps);
        moving.push_back(e->moving_amount_mm);
      }
      s.collapse += e->failure == "collapse";
      s.grasp_failed += e->failure == "grasp_failed";
      s.step_limit += e->failure == "step_limit";
      s.sim_fault += e->failure == "sim_fault";
    }
    std::tie(s.success_low, s.success_high) = WilsonInterval(s.successes, s.episodes);
    std::tie(s.steps_mean, s.steps_ci) = MeanInterval(steps);
    std::tie(s.moving_mean_mm, s.moving_ci_mm) = MeanInterval(moving);
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(), [](const MethodSummary& a, const MethodSummary& b) {
    const int sa = OrderOf(kSuiteOrder, a.suite), sb = OrderOf(kSuiteOrder, b.suite);
    if (sa != sb) return sa < sb;
    return OrderOf(kMethodOrder, a.method) < OrderOf(kMethodOrder, b.method);
  });
  return out;
}

std::string TablesMarkdown(const std::vector<MethodSummary>& summary) {
  std::string out;
  std::string suite;
  for (const MethodSummary& s : summary) {
    if (s.suite != suite) {
      suite = s.suite;
      const std::string title = suite == "patterns"      ? "Table I: the ten patterns"
                                : suite == "slide suite" ? "Table I layout: the slide suite"
                                : suite == "Scene A" || suite == "Scene B" ? "Table II: " + suite
                                : suite == "random piles" ? "Large study: random piles"
                                                          : "Scene set: " + suite;
      out += fmt::format(
          "\n## {}\n\n| method | success | 95% interval | clean | action steps | "
          "moving amount (mm) | held slide | collapse | grasp failed | step limit | fault |\n"
          "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
          title);
    }
    out += fmt::format("| {} | {}/{} | {:.0f}–{:.0f}% | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                       s.method, s.successes, s.episodes, 100 * s.success_low, 100 * s.success_high,
                       s.clean, MeanText(s, s.steps_mean, s.steps_ci, 2),
                       MeanText(s, s.moving_mean_mm, s.moving_ci_mm, 1), s.held_slide, s.collapse,
                       s.grasp_failed, s.step_limit, s.sim_fault);
  }
  return "# clutterpick results\n\nAction steps and moving amount are means over the successful "
         "episodes, ± the half-width of their 95% interval; the success interval is "
         "Wilson's. Clean: successes where nothing collapsed at any step, the grasp's included. "
         "Held slide: successes with a slide that held a box.\n" +
         out;
}

std::string TablesCsv(const std::vector<MethodSummary>& summary) {
  std::string out =
      "suite,method,episodes,successes,success_low,success_high,steps_mean,steps_ci95,"
      "moving_mean_mm,moving_ci95_mm,collapse,grasp_failed,step_limit,sim_fault,clean,"
      "held_slide\n";
  for (const MethodSummary& s : summary) {
    out += fmt::format("{},{},{},{},{:.4f},{:.4f},{:.3f},{:.3f},{:.2f},{:.2f},{},{},{},{},{},{}\n",
                       s.suite, s.method, s.episodes, s.successes, s.success_low, s.success_high,
                       s.steps_mean, s.steps_ci, s.moving_mean_mm, s.moving_ci_mm, s.collapse,
                       s.grasp_failed, s.step_limit, s.sim_fault, s.clean, s.held_slide);
  }
  return out;
}

namespace {

// The page's head, its style and its title.
std::string PageHead(const std::string& title) {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n"
      "<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}"
      "table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:3px "
      "8px;text-align:right}}th{{background:#eee}}td:first-child{{text-align:left}}"
      ".steps{{display:flex;flex-wrap:wrap;gap:10px}}.step{{border:1px solid #ccc;padding:4px;"
      "font-size:12px;max-width:340px}}.step img{{display:block;width:330px}}"
      ".ok{{color:#070}}.bad{{color:#b00}}.bar{{background:#4a7;height:14px}}</style></head>"
      "<body>\n<h1>{0}</h1>\n",
      Escape(title));
}

// A table per suite, a row per method with a bar of its success rate.
std::string SummaryTablesHtml(const std::vector<MethodSummary>& summary) {
  std::string html;
  std::string suite;
  for (const MethodSummary& s : summary) {
    if (s.suite != suite) {
      if (!suite.empty()) html += "</table>\n";
      suite = s.suite;
      html += fmt::format(
          "<h2>{}</h2>\n<table><tr><th>method</th><th>success</th><th>95% interval</th>"
          "<th>chart</th><th>clean</th><th>action steps</th><th>moving amount (mm)</th>"
          "<th>held slide</th><th>collapse</th><th>grasp failed</th><th>step limit</th>"
          "<th>fault</th></tr>\n",
          Escape(suite));
    }
    const double rate = s.episodes ? static_cast<double>(s.successes) / s.episodes : 0.0;
    html += fmt::format(
        "<tr><td>{}</td><td>{}/{}</td><td>{:.0f}–{:.0f}%</td><td style=\"width:160px\"><div "
        "class=\"bar\" style=\"width:{:.0f}%\"></div></td><td>{}</td><td>{}</td><td>{}</td><td>{}"
        "</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        Escape(s.method), s.successes, s.episodes, 100 * s.success_low, 100 * s.success_high,
        100 * rate, s.clean, MeanText(s, s.steps_mean, s.steps_ci, 2),
        MeanText(s, s.moving_mean_mm, s.moving_ci_mm, 1), s.held_slide, s.collapse, s.grasp_failed,
        s.step_limit, s.sim_fault);
  }
  if (!suite.empty()) html += "</table>\n";
  return html;
}

// One row per episode: its scene, method, result, action steps and moving amount.
std::string EpisodeTableHtml(const std::vector<EpisodeResult>& episodes) {
  std::string html =
      "<h2>Episodes</h2>\n<table><tr><th>scene</th><th>method</th><th>result</th>"
      "<th>action steps</th><th>moving amount (mm)</th></tr>\n";
  for (const EpisodeResult& e : episodes) {
    html += fmt::format(
        "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td><td>{:.1f}</td></tr>\n",
        Escape(e.scene), Escape(e.method), e.success ? "ok" : "bad",
        e.success ? "success" : Escape(e.failure), e.action_steps, e.moving_amount_mm);
  }
  return html + "</table>\n";
}

// The pile before a step from above, what perception saw dashed, and the step's action: a
// slide's arrow and held box, or a remove's or grasp's gripper.
TopDownPicture StepPicture(const EpisodeResult& e, const EpisodeStep& s) {
  TopDownPicture picture = PictureOfState(s.true_before, e.ids, e.table);
  picture.outlines = s.perceived;
  if (const auto* slide = std::get_if<core::Slide>(&s.world_action)) {
    const core::Vec2 from = s.true_before.objects[0].pos.head<2>();
    picture.arrow = PictureArrow{
        from, from + 2.0 * slide->distance_m * core::SlideDirectionVector(slide->direction)};
    for (PictureBox& box : picture.boxes) {
      box.supported = slide->support >= 0 && box.label == e.ids[slide->support];
    }
  } else if (s.pose) {
    const cell::GripperConfig gripper;
    picture.gripper = PictureGripper{s.pose->center, s.pose->closing_yaw, s.pose->opening_m,
                                     gripper.finger_thickness_m, gripper.pad_width_m};
  }
  return picture;
}

// Step k (from 0) of an episode: its pictures and figures.
std::string StepHtml(const EpisodeResult& e, size_t k) {
  const EpisodeStep& s = e.steps[k];
  std::string removed;
  for (int i = 1; i < s.true_before.size(); ++i) {
    if (!s.true_before.objects[i].present) removed += (removed.empty() ? "" : ", ") + e.ids[i];
  }
  std::string html = "<div class=\"step\">";
  html += ImageTag(TopDownPngBytes(StepPicture(e, s), 550.0), "step " + std::to_string(k + 1));
  html += ImageTag(s.depth_png, "depth " + std::to_string(k + 1));
  html += fmt::format(
      "<b>{}. {}</b> {}<br>value {:.2f} · {} simulations · {} model calls · {:.0f} ms<br>"
      "occlusion {:.2f} · graspability {:.2f} · {} particles{} · moved {:.1f} mm{}{}</div>\n",
      k + 1, Escape(s.action), s.ok ? "" : "(" + Escape(s.reason) + ")", s.value, s.simulations,
      s.model_calls, s.plan_ms, s.occlusion, s.graspability, s.belief_particles,
      s.belief_rebuilt ? " (prior rebuilt)" : "", s.moving_amount_mm,
      removed.empty() ? "" : "<br>removed before: " + Escape(removed),
      s.collapse ? " · <span class=\"bad\">collapse</span>" : "");
  return html;
}

// Every step of each episode that kept its images.
std::string EpisodeStepsHtml(const std::vector<EpisodeResult>& episodes) {
  std::string html;
  for (const EpisodeResult& e : episodes) {
    if (e.steps.empty() || e.steps.front().depth_png.empty()) continue;
    html += fmt::format("<h3>{} — {}: <span class=\"{}\">{}</span></h3>\n<div class=\"steps\">\n",
                        Escape(e.scene), Escape(e.method), e.success ? "ok" : "bad",
                        e.success ? "success" : Escape(e.failure));
    for (size_t k = 0; k < e.steps.size(); ++k) html += StepHtml(e, k);
    html += "</div>\n";
  }
  return html;
}

}  // namespace

std::string ReportHtml(const std::vector<EpisodeResult>& episodes,
                       const std::vector<MethodSummary>& summary, const std::string& title) {
  std::string html = PageHead(title);
  html += SummaryTablesHtml(summary);
  html += EpisodeTableHtml(episodes);
  html += EpisodeStepsHtml(episodes);
  // The page checks its own pictures once loaded (scripts/check_report.sh reads the verdict
  // from a headless browser's DOM).
  html +=
      "<script>window.addEventListener('load', () => { const images = [...document.images]; "
      "const missing = images.filter(i => !(i.complete && i.naturalWidth > 0)).length; "
      "document.body.setAttribute('data-images', images.length + ' loaded, ' + missing + "
      "' missing'); });</script>\n";
  html += "</body></html>\n";
  return html;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(position));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (position - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::vector<MethodSummary> WriteResults(const std::vector<EpisodeResult>& episodes,
                                        const fs::path& out, const std::string& title,
                                        const std::string& model_name) {
  fs::create_directories(out);
  ordered_json list = ordered_json::array();
  ordered_json timing = ordered_json::array();
  std::vector<double> plan_ms, model_calls;
  for (const EpisodeResult& e : episodes) {
    list.push_back(eval::EpisodeJson(e, false));
    ordered_json steps = ordered_json::array();
    for (const EpisodeStep& s : e.steps) {
      steps.push_back(RoundDecimals(s.plan_ms, 1));
      if (e.method != "simple" && e.method != "simple-target") {
        plan_ms.push_back(s.plan_ms);
        model_calls.push_back(static_cast<double>(s.model_calls));
      }
    }
    timing.push_back({{"scene", e.scene}, {"method", e.method}, {"plan_ms", steps}});
  }
  const std::vector<MethodSummary> summary = Summarise(episodes);
  core::WriteTextAtomically(out / "results.json",
                            ordered_json{{"model", model_name}, {"episodes", list}}.dump(1) + "\n");
  core::WriteTextAtomically(
      out / "timing.json",
      ordered_json{{"decisions", plan_ms.size()},
                   {"plan_ms_median", RoundDecimals(Percentile(plan_ms, 0.5), 1)},
                   {"plan_ms_p90", RoundDecimals(Percentile(plan_ms, 0.9), 1)},
                   {"model_calls_median", RoundDecimals(Percentile(model_calls, 0.5), 1)},
                   {"episodes", timing}}
              .dump(1) +
          "\n");
  core::WriteTextAtomically(out / "table.md", TablesMarkdown(summary));
  core::WriteTextAtomically(out / "table.csv", TablesCsv(summary));
  core::WriteTextAtomically(out / "report.html", ReportHtml(episodes, summary, title));
  return summary;
}

}  // namespace clutterpick::report
