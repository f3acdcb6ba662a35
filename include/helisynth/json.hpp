#pragma once
// The JSON vocabulary every reader and writer shares: Eigen matrices and vectors as JSON arrays
// (one nlohmann adl_serializer), and one name table per enum, used by the file readers and
// writers, to_string and the command line (CLI::CheckedTransformer).
#include <array>
#include <cmath>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"

// Vectors (one column at compile time) are flat arrays [v0, v1, ...]; every other matrix is an
// array of rows [[m00, m01], [m10, m11]], as in the schemas. from_json throws InputError with a
// pointer relative to the matrix ("/2/1"); read_at() below prefixes the matrix's own pointer.
namespace nlohmann {
template <typename Scalar, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
struct adl_serializer<Eigen::Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>> {
  using Matrix = Eigen::Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>;

  template <typename Json>
  static void to_json(Json& j, const Matrix& m) {
    j = Json::array();
    if constexpr (Cols == 1) {
      for (Eigen::Index i = 0; i < m.rows(); ++i) j.push_back(m(i));
    } else {
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        Json row = Json::array();
        for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
        j.push_back(std::move(row));
      }
    }
  }

  template <typename Json>
  static void from_json(const Json& j, Matrix& m) {
    using helisynth::InputError;
    const auto count = [](std::size_t n) { return std::to_string(n); };
    const auto entry = [](const Json& v, const std::string& at) -> Scalar {
      if (!v.is_number()) throw InputError(at, "expected a number, got " + std::string(v.type_name()));
      const Scalar x = v.template get<Scalar>();
      if (!std::isfinite(x)) throw InputError(at, "not a finite number");
      return x;
    };
    if (!j.is_array() || j.empty()) throw InputError("", "expected a non-empty array");
    const auto rows = static_cast<Eigen::Index>(j.size());
    if (Rows != Eigen::Dynamic && rows != Rows)
      throw InputError("", "expected " + count(Rows) + " entries, got " + count(j.size()));
    if constexpr (Cols == 1) {
      m.resize(rows, 1);
      for (Eigen::Index i = 0; i < rows; ++i)
        m(i) = entry(j[static_cast<std::size_t>(i)], "/" + std::to_string(i));
    } else {
      if (!j[0].is_array() || j[0].empty()) throw InputError("/0", "expected a non-empty array of numbers");
      const auto cols = static_cast<Eigen::Index>(j[0].size());
      if (Cols != Eigen::Dynamic && cols != Cols)
        throw InputError("/0", "expected " + count(Cols) + " entries, got " + count(j[0].size()));
      m.resize(rows, cols);
      for (Eigen::Index i = 0; i < rows; ++i) {
        const Json& row = j[static_cast<std::size_t>(i)];
        const std::string at = "/" + std::to_string(i);
        if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
          throw InputError(at, "expected an array of " + count(static_cast<std::size_t>(cols)) +
                                   " numbers (rows of equal length)");
        for (Eigen::Index k = 0; k < cols; ++k)
          m(i, k) = entry(row[static_cast<std::size_t>(k)], at + "/" + std::to_string(k));
      }
    }
  }
};
}  // namespace nlohmann

namespace helisynth {

/// `root[pointer]` converted to T; a missing member or a conversion error is an InputError at
/// that pointer (nested pointers from the Eigen serializer are appended).
template <typename T>
T read_at(const nlohmann::json& root, const std::string& pointer) {
  const nlohmann::json::json_pointer p(pointer);
  if (!root.contains(p)) throw InputError(pointer, "missing");
  try {
    T value = root.at(p).get<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) throw InputError("", "not a finite number");
    }
    return value;
  } catch (const InputError& e) {
    throw InputError(pointer + e.path(), e.reason());
  } catch (const nlohmann::json::exception&) {
    const char* expected = std::is_same_v<T, bool>          ? "a boolean"
                           : std::is_arithmetic_v<T>        ? "a number"
                           : std::is_same_v<T, std::string> ? "a string"
                                                            : "another type";
    throw InputError(pointer, std::string("expected ") + expected + ", got " + root.at(p).type_name());
  }
}

// ---------------------------------------------------------------------------------------------
// Enum names. EnumNames<E>::table is the one place each enum's spelling lives.

template <typename E>
struct EnumNames {};

template <>
struct EnumNames<Objective> {
  static constexpr std::array<std::pair<Objective, const char*>, 3> table{{
      {Objective::Feasibility, "feasibility"},
      {Objective::MaxDecay, "max-decay"},
      {Objective::AnalyticCenter, "analytic-center"},
  }};
};

template <>
struct EnumNames<Law> {
  static constexpr std::array<std::pair<Law, const char*>, 2> table{{
      {Law::Blf, "blf"},
      {Law::Quadratic, "quadratic"},
  }};
};

template <>
struct EnumNames<LmiLayout> {
  static constexpr std::array<std::pair<LmiLayout, const char*>, 2> table{{
      {LmiLayout::Corrected, "corrected"},
      {LmiLayout::AsPrinted, "as-printed"},
  }};
};

template <>
struct EnumNames<LmiForm> {
  static constexpr std::array<std::pair<LmiForm, const char*>, 2> table{{
      {LmiForm::Paper, "paper"},
      {LmiForm::Sound, "sound"},
  }};
};

template <>
struct EnumNames<RateBound> {
  static constexpr std::array<std::pair<RateBound, const char*>, 2> table{{
      {RateBound::Norm, "norm"},
      {RateBound::Polytopic, "polytopic"},
  }};
};

// ObserverInit::Explicit is written as an object {x1hat, x2hat}, never as a name.
template <>
struct EnumNames<ObserverInit> {
  static constexpr std::array<std::pair<ObserverInit, const char*>, 2> table{{
      {ObserverInit::Zero, "zero"},
      {ObserverInit::Alpha, "alpha"},
  }};
};

template <>
struct EnumNames<Integrator> {
  static constexpr std::array<std::pair<Integrator, const char*>, 2> table{{
      {Integrator::Rk4, "rk4"},
      {Integrator::Dopri5, "dopri5"},
  }};
};

template <>
struct EnumNames<Arithmetic> {
  static constexpr std::array<std::pair<Arithmetic, const char*>, 2> table{{
      {Arithmetic::Portable, "portable"},
      {Arithmetic::Libm, "libm"},
  }};
};

template <>
struct EnumNames<FailureKind> {
  static constexpr std::array<std::pair<FailureKind, const char*>, 7> table{{
      {FailureKind::Assumption, "assumption"},
      {FailureKind::Constraint, "constraint"},
      {FailureKind::Domain, "domain"},
      {FailureKind::Plant, "plant"},
      {FailureKind::NonFinite, "non-finite"},
      {FailureKind::Integration, "integration"},
      {FailureKind::Actuator, "actuator"},
  }};
};

template <>
struct EnumNames<SolveStatus> {
  static constexpr std::array<std::pair<SolveStatus, const char*>, 3> table{{
      {SolveStatus::Feasible, "feasible"},
      {SolveStatus::Infeasible, "infeasible"},
      {SolveStatus::Inaccurate, "inaccurate"},
  }};
};

template <>
struct EnumNames<SolveReason> {
  static constexpr std::array<std::pair<SolveReason, const char*>, 4> table{{
      {SolveReason::Decided, "decided"},
      {SolveReason::IterationLimit, "iteration-limit"},
      {SolveReason::GapTooWide, "gap-too-wide"},
      {SolveReason::NumericalFailure, "numerical-failure"},
  }};
};

template <>
struct EnumNames<LinearSolver> {
  static constexpr std::array<std::pair<LinearSolver, const char*>, 2> table{{
      {LinearSolver::Dense, "dense"},
      {LinearSolver::Mumps, "mumps"},
  }};
};

template <typename E, typename = void>
struct has_enum_names : std::false_type {};
template <typename E>
struct has_enum_names<E, std::void_t<decltype(EnumNames<E>::table)>> : std::true_type {};

/// The name of `value`; "unknown" for a value outside the table (ObserverInit::Explicit).
template <typename E>
const char* enum_name(E value) {
  for (const auto& [v, name] : EnumNames<E>::table) {
    if (v == value) return name;
  }
  return "unknown";
}

template <typename E>
std::optional<E> enum_from_name(const std::string& name) {
  for (const auto& [v, n] : EnumNames<E>::table) {
    if (name == n) return v;
  }
  return std::nullopt;
}

/// "\"a\", \"b\"": the accepted names, for messages.
template <typename E>
std::string enum_name_list() {
  std::string out;
  for (const auto& entry : EnumNames<E>::table) {
    out += (out.empty() ? "\"" : ", \"") + std::string(entry.second) + "\"";
  }
  return out;
}

/// Name -> value, for CLI::CheckedTransformer.
template <typename E>
std::map<std::string, E> enum_name_map() {
  std::map<std::string, E> out;
  for (const auto& [v, name] : EnumNames<E>::table) out.emplace(name, v);
  return out;
}

/// The enum named by the string `value`; InputError at `path` naming the accepted names.
template <typename E>
E enum_at(const nlohmann::json& value, const std::string& path) {
  if (value.is_string()) {
    if (const std::optional<E> e = enum_from_name<E>(value.get_ref<const std::string&>())) return *e;
  }
  throw InputError(path, "expected one of " + enum_name_list<E>() + "; got " +
                             value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

/// Enums are written as their names, and read back from them.
template <typename E, std::enable_if_t<has_enum_names<E>::value, int> = 0>
void to_json(nlohmann::json& j, E value) {
  j = enum_name(value);
}
template <typename E, std::enable_if_t<has_enum_names<E>::value, int> = 0>
void from_json(const nlohmann::json& j, E& value) {
  value = enum_at<E>(j, "");
}

}  // namespace helisynth
