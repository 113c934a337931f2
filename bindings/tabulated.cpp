// SPDX-License-Identifier: BSD-3-Clause
// Tabulated interactions (tabulated.hpp, docs/fields.md "Tabulated interactions"): build,
// load, evaluate and check tables; touchless.tables is the Python layer (cache, progress).
#include <pybind11/functional.h>

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <utility>
#include <memory>

#include "bindings.hpp"
#include "touchless/tabulated.hpp"

namespace touchless::python {

namespace {

using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowsX21 = Eigen::Matrix<double, Eigen::Dynamic, kTableChannels, Eigen::RowMajor>;

std::string hex_key(std::uint64_t k) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(k));
  return buf;
}

TableGrid make_grid(double r_min_m, double r_max_m, int n_face, int n_radial, double radial_focus) {
  TableGrid g;
  g.r_min_m = r_min_m, g.r_max_m = r_max_m, g.n_face = n_face, g.n_radial = n_radial, g.radial_focus = radial_focus;
  return g;
}

// The record's real-valued fields by name: one list for both directions of the conversion.
constexpr std::pair<const char*, double TableAccuracy::*> kAccuracyFields[] = {
    {"phi_S_V", &TableAccuracy::phi_S_V},         {"phi_T_V", &TableAccuracy::phi_T_V},
    {"F_rel_max", &TableAccuracy::F_rel_max},     {"L_rel_max", &TableAccuracy::L_rel_max},
    {"L_ST_rel_max", &TableAccuracy::L_ST_rel_max}, {"C_rel_max", &TableAccuracy::C_rel_max}};

py::dict accuracy_dict(const TableAccuracy& a) {
  py::dict d;
  d["n_points"] = a.n_points;
  for (const auto& [name, field] : kAccuracyFields) d[name] = a.*field;
  return d;
}

RowsX21 sample(const CoefficientFn& f, const RowsX3& p) {
  RowsX21 out(p.rows(), kTableChannels);
  double buf[kTableStride];
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    f(p.row(i).transpose(), buf);
    for (int c = 0; c < kTableChannels; ++c) out(i, c) = buf[c];
  }
  return out;
}

TableAccuracy accuracy_from(const py::dict& d) {
  TableAccuracy a;
  for (auto item : d) {
    const std::string k = py::str(item.first);
    if (k == "n_points") {
      a.n_points = item.second.cast<long>();
      continue;
    }
    const auto* f = std::find_if(std::begin(kAccuracyFields), std::end(kAccuracyFields),
                                 [&](const auto& e) { return k == e.first; });
    if (f == std::end(kAccuracyFields))
      throw InvalidInput("accuracy", k,
                         "unknown key; known: n_points, phi_S_V, phi_T_V, F_rel_max, L_rel_max, L_ST_rel_max, C_rel_max");
    a.*(f->second) = item.second.cast<double>();
  }
  return a;
}

}  // namespace

void bind_tabulated(py::module_& m) {
  m.attr("table_format_version") = kTableFormatVersion;
  py::class_<TabulatedInteraction>(
      m, "Table",
      "A tabulated interaction (docs/fields.md \"Tabulated interactions\"): the 21 coefficients of\n"
      "the potential decomposition and the capacitance on a shell r_min_m <= |r| <= r_max_m,\n"
      "tricubic on a cubed sphere times s = (r_min - a) / (r - a), a = radial_focus * r_min_m.\n"
      "Immutable; shared by the runs of a process.")
      .def_property_readonly("key", [](const TabulatedInteraction& t) { return hex_key(t.table().key); },
                             "hash of the model, servicer, k_c, domain and resolution (16 hex digits)")
      .def_property_readonly("r_min_m", [](const TabulatedInteraction& t) { return t.table().grid.r_min_m; })
      .def_property_readonly("r_max_m", [](const TabulatedInteraction& t) { return t.table().grid.r_max_m; })
      .def_property_readonly("n_face", [](const TabulatedInteraction& t) { return t.table().grid.n_face; })
      .def_property_readonly("n_radial", [](const TabulatedInteraction& t) { return t.table().grid.n_radial; })
      .def_property_readonly("radial_focus", [](const TabulatedInteraction& t) { return t.table().grid.radial_focus; })
      .def_property_readonly("nodes", [](const TabulatedInteraction& t) { return t.table().grid.nodes(); })
      .def_property_readonly("nbytes",
                             [](const TabulatedInteraction& t) { return t.table().values.size() * sizeof(double); },
                             "bytes of node values in memory (and in the file)")
      .def_property_readonly("servicer_radius_m",
                             [](const TabulatedInteraction& t) { return t.table().servicer_radius_m; })
      .def_property_readonly("contact_m", [](const TabulatedInteraction& t) { return t.table().contact_m; },
                             "[m] conservative contact distance of the model (r_min_m exceeds it)")
      .def_property_readonly("k_c", [](const TabulatedInteraction& t) { return t.table().k_c; })
      .def_property_readonly("description", [](const TabulatedInteraction& t) { return t.table().description; })
      .def_property_readonly("source", [](const TabulatedInteraction& t) { return t.table().source; },
                             "how the values were obtained: 'msm', or e.g. 'bem-corrected;...' (docs/fields.md)")
      .def(
          "with_accuracy",
          [](const TabulatedInteraction& t, const py::dict& accuracy) {
            auto d = std::make_shared<TableData>(t.table());
            d->accuracy = accuracy_from(accuracy);
            return TabulatedInteraction(std::shared_ptr<const TableData>(d));
          },
          py::arg("accuracy"), "a copy with another held-out error record (keys of `accuracy`)")
      .def_property_readonly("path", [](const TabulatedInteraction& t) { return t.table().path; })
      .def_property_readonly("accuracy", [](const TabulatedInteraction& t) { return accuracy_dict(t.table().accuracy); },
                             "held-out error against the model it replaces, recorded at build time")
      .def(
          "coefficients",
          [](const TabulatedInteraction& t, const RowsX3& p) {
            return sample([&t](const Eigen::Vector3d& r, double* o) { t.coefficients(r, o); }, p);
          },
          py::arg("positions_B"),
          "(n, 21) coefficients at the servicer positions (n, 3) [m]: F_SS, F_ST, F_TT [N/V^2] on the\n"
          "target, L_SS, L_ST, L_TT [N m/V^2] (3 each), C_SS, C_ST, C_TT [F]")
      .def(
          "evaluate",
          [](const TabulatedInteraction& t, const Eigen::Vector3d& r, double phi_S, double phi_T) {
            const TabulatedResult res = t.evaluate(r, phi_S, phi_T);
            py::dict d;
            d["F_S_B"] = res.F_S_B;
            d["F_T_B"] = res.F_T_B;
            d["L_T_B"] = res.L_T_B;
            d["L_ST_B"] = res.L_ST_B;
            d["q_S"] = res.q_S[0];
            d["q_T"] = res.q_T[0];
            d["C_F"] = res.C_F;
            return d;
          },
          py::arg("servicer_position_B"), py::arg("phi_S"), py::arg("phi_T"),
          "force F_S_B [N], F_T_B, torque L_T_B [N m], L_ST_B, charges q_S, q_T [C], C_F [F] at one point")
      .def(
          "save", [](const TabulatedInteraction& t, const std::string& path) { save_table(t.table(), path); },
          py::arg("path"), "writes the table file (atomically)");

  m.def(
      "build_table",
      [](const Scenario& s, double r_min_m, double r_max_m, int n_face, int n_radial, double radial_focus, int threads,
         const std::function<void(long, long)>& progress, long heldout) {
        const TableGrid g = make_grid(r_min_m, r_max_m, n_face, n_radial, radial_focus);
        BuildProgress cb;
        if (progress)
          cb = [&progress](long done, long total) {
            py::gil_scoped_acquire gil;
            progress(done, total);
          };
        std::shared_ptr<const TableData> t;
        {
          py::gil_scoped_release release;
          t = std::make_shared<const TableData>(build_scenario_table(s, g, threads, cb, heldout));
        }
        return TabulatedInteraction(t);
      },
      py::arg("scenario"), py::arg("r_min_m") = 12.5, py::arg("r_max_m") = 40.0, py::arg("n_face") = 48,
      py::arg("n_radial") = 24, py::arg("radial_focus") = TableGrid{}.radial_focus, py::arg("threads") = 0,
      py::arg("progress") = nullptr, py::arg("heldout") = 2000,
      "Builds the table of the scenario's truth (truth model from the true CM, servicer model\n"
      "of servicer_spheres, k_c) on `threads` threads (0: all); progress(done, total) is called\n"
      "about every 0.1 s. The held-out error on `heldout` random points is recorded.");
  m.def(
      "table_node_positions",
      [](double r_min_m, double r_max_m, int n_face, int n_radial, double radial_focus) {
        const Eigen::Matrix3Xd P = table_node_positions(make_grid(r_min_m, r_max_m, n_face, n_radial, radial_focus));
        return RowsX3(P.transpose());
      },
      py::arg("r_min_m"), py::arg("r_max_m"), py::arg("n_face"), py::arg("n_radial"),
      py::arg("radial_focus") = TableGrid{}.radial_focus,
      "(nodes, 3) [m] node positions of a grid (from the target CM, in B), in the order of the\n"
      "values table_from_values and compose_table take");
  m.def(
      "table_errors",
      [](const TabulatedInteraction& t, const RowsX3& p, const RowsX21& reference, double phi_S_V, double phi_T_V) {
        if (reference.rows() != p.rows())
          throw InvalidInput("reference.rows", std::to_string(reference.rows()),
                             "must equal the number of positions (" + std::to_string(p.rows()) + ")");
        const Eigen::Matrix3Xd P = p.transpose();
        const TablePointErrors e = table_point_errors(t, P, reference.data(), kTableChannels, phi_S_V, phi_T_V);
        const auto array = [](const std::vector<double>& v) {
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size())));
        };
        py::dict d;
        d["F"] = array(e.F);
        d["L"] = array(e.L);
        d["L_ST"] = array(e.L_ST);
        d["C"] = array(e.C);
        d["accuracy"] = accuracy_dict(summarize_accuracy(e, phi_S_V, phi_T_V));
        return d;
      },
      py::arg("table"), py::arg("positions_B"), py::arg("reference"), py::arg("phi_S_V"), py::arg("phi_T_V"),
      "The table's errors against reference coefficients (n, 21) at positions (n, 3) [m], the\n"
      "held-out measures of the build (tabulated.hpp table_point_errors): arrays F, L (two per\n"
      "point: +phi_S, -phi_S), L_ST, C (one per point), and `accuracy`, the record they make.");
  m.def(
      "compose_table",
      [](const Scenario& s, const TabulatedInteraction& base, const RowsX21& correction, int n_face, int n_radial,
         double radial_focus, const std::string& source, const std::string& description, double contact_m) {
        if (source.empty() || source == "msm")
          throw InvalidInput("source", source, "a composed table names its own source (not 'msm')");
        const TableGrid& g = base.table().grid;
        validate_grid(g, contact_m, "table");
        const TableGrid gc = make_grid(g.r_min_m, g.r_max_m, n_face, n_radial, radial_focus);
        const TableData corr = table_from_values(gc, correction.data(), correction.rows());
        auto t = std::make_shared<TableData>(corrected_table(base.table(), corr));
        t->source = source;
        t->description = description;
        t->contact_m = contact_m;
        t->servicer_radius_m = s.servicer_radius_m;
        t->k_c = s.k_c;
        t->accuracy = TableAccuracy{};
        t->key = source_table_key(s, g, source);
        return TabulatedInteraction(std::shared_ptr<const TableData>(t));
      },
      py::arg("scenario"), py::arg("base"), py::arg("correction"), py::arg("n_face"), py::arg("n_radial"),
      py::arg("radial_focus"), py::arg("source"), py::arg("description"), py::arg("contact_m"),
      "base + the correction (nodes x 21 physical coefficients on the coarser grid n_face x\n"
      "n_radial x radial_focus of base's domain, interpolated at base's nodes): a table of `source`, keyed by\n"
      "source_table_key(scenario, ...), its accuracy record empty (Table.with_accuracy).");
  m.def(
      "source_table_key",
      [](const Scenario& s, const std::string& source, double r_min_m, double r_max_m, int n_face, int n_radial,
         double radial_focus) {
        return hex_key(source_table_key(s, make_grid(r_min_m, r_max_m, n_face, n_radial, radial_focus), source));
      },
      py::arg("scenario"), py::arg("source"), py::arg("r_min_m") = 12.5, py::arg("r_max_m") = 40.0,
      py::arg("n_face") = 48, py::arg("n_radial") = 24, py::arg("radial_focus") = TableGrid{}.radial_focus,
      "The key of a table of another source than the MSM truth (target, true CM, servicer radius,\n"
      "k_c, grid and the source string).");
  m.def(
      "load_table", [](const std::string& path) { return TabulatedInteraction(load_table_shared(path)); },
      py::arg("path"),
      "Reads and checks a table file (one copy per process); ValueError naming the file and the\n"
      "fault for a missing, truncated, corrupted or other-version file.");
  m.def(
      "parse_table",
      [](const py::bytes& data, const std::string& path) {
        return TabulatedInteraction(std::make_shared<const TableData>(parse_table(std::string(data), path)));
      },
      py::arg("data"), py::arg("path") = "<bytes>", "A table from the bytes of a table file (the loader's core).");
  m.def(
      "table_key",
      [](const Scenario& s, double r_min_m, double r_max_m, int n_face, int n_radial, double radial_focus) {
        return hex_key(scenario_table_key(s, make_grid(r_min_m, r_max_m, n_face, n_radial, radial_focus)));
      },
      py::arg("scenario"), py::arg("r_min_m") = 12.5, py::arg("r_max_m") = 40.0, py::arg("n_face") = 48,
      py::arg("n_radial") = 24, py::arg("radial_focus") = TableGrid{}.radial_focus,
      "The cache key of the scenario truth's table with this domain and resolution.");
  m.def(
      "check_truth_table", [](const Scenario& s) { scenario_tabulated_truth(s); }, py::arg("scenario"),
      "Reads Scenario.truth_table and checks its key against the scenario (ValueError naming the\n"
      "file and the fault); simulate() does the same when the run starts.");
  m.def(
      "table_contact_m",
      [](const Scenario& s) { return contact_distance_m(scenario_truth_target(s), scenario_truth_servicer(s)); },
      py::arg("scenario"), "[m] conservative contact distance of the scenario's truth (any direction)");
  m.def(
      "truth_coefficients",
      [](const Scenario& s, const RowsX3& p) {
        const CoefficientFn f = msm_sampler(scenario_truth_target(s), scenario_truth_servicer(s), s.k_c)();
        py::gil_scoped_release release;
        return sample(f, p);
      },
      py::arg("scenario"), py::arg("positions_B"),
      "(n, 21) coefficients of the scenario's direct truth at positions (n, 3) [m] from the true CM\n"
      "(the reference a table is checked against; Table.coefficients' order).");
}

}  // namespace touchless::python
