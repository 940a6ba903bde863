#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/launch/launch.hpp"
#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::cli {

ArgParser::ArgParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {}

void ArgParser::positional(const std::string& name, const std::string& help, std::string* out,
                           bool required) {
  positionals_.push_back({name, help, out, required});
}

void ArgParser::positionals(const std::string& name, const std::string& help,
                            std::vector<std::string>* out) {
  rest_ = {name, help, nullptr, true};
  rest_out_ = out;
}

void ArgParser::option(const std::string& name, const std::string& metavar, const std::string& help,
                       std::string* out) {
  options_.push_back({name, metavar, help, [out](const std::string& v) { *out = v; }});
}

void ArgParser::option(const std::string& name, const std::string& metavar, const std::string& help,
                       int* out) {
  options_.push_back({name, metavar, help, [out, name](const std::string& v) {
                        char* end = nullptr;
                        const long x = std::strtol(v.c_str(), &end, 10);
                        if (v.empty() || *end != '\0' || x < -2147483647 || x > 2147483647)
                          throw UsageError{name + ": expected an integer, found \"" + v + "\""};
                        *out = static_cast<int>(x);
                      }});
}

void ArgParser::option(const std::string& name, const std::string& metavar, const std::string& help,
                       double* out) {
  options_.push_back({name, metavar, help, [out, name](const std::string& v) {
                        char* end = nullptr;
                        const double x = std::strtod(v.c_str(), &end);
                        if (v.empty() || *end != '\0' || !std::isfinite(x))
                          throw UsageError{name + ": expected a number, found \"" + v + "\""};
                        *out = x;
                      }});
}

void ArgParser::repeated(const std::string& name, const std::string& metavar,
                         const std::string& help, std::vector<std::string>* out) {
  options_.push_back({name, metavar, help, [out](const std::string& v) { out->push_back(v); }});
}

void ArgParser::flag(const std::string& name, const std::string& help, bool* out) {
  Spec s{name, "", help, [out](const std::string&) { *out = true; }};
  s.is_flag = true;
  options_.push_back(std::move(s));
}

void ArgParser::require(const std::string& name) {
  if (Spec* s = find(name)) s->required = true;
}

ArgParser::Spec* ArgParser::find(const std::string& name) {
  for (auto& s : options_)
    if (s.name == name) return &s;
  return nullptr;
}

bool ArgParser::given(const std::string& name) const {
  for (const auto& s : options_)
    if (s.name == name) return s.seen;
  return false;
}

bool ArgParser::parse(const std::vector<std::string>& args) {
  std::size_t next_positional = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << usage();
      return false;
    }
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string name = a, value;
      bool has_value = false;
      if (const auto eq = a.find('='); eq != std::string::npos) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
        has_value = true;
      }
      Spec* s = find(name);
      if (!s) {
        std::string known;
        for (const auto& o : options_) known += " " + o.name;
        throw UsageError{"unknown option " + name + " (options:" + known + " --help)"};
      }
      if (s->is_flag) {
        if (has_value) throw UsageError{name + " takes no value"};
      } else if (!has_value) {
        if (i + 1 >= args.size()) throw UsageError{name + " needs a value (" + s->metavar + ")"};
        value = args[++i];
      }
      s->set(value);
      s->seen = true;
      continue;
    }
    if (next_positional < positionals_.size()) {
      *positionals_[next_positional++].out = a;
    } else if (rest_out_) {
      rest_out_->push_back(a);
    } else {
      throw UsageError{"unexpected argument \"" + a + "\""};
    }
  }
  for (std::size_t k = next_positional; k < positionals_.size(); ++k)
    if (positionals_[k].required) throw UsageError{"missing " + positionals_[k].name};
  if (rest_out_ && rest_out_->empty()) throw UsageError{"missing " + rest_.name};
  for (const auto& s : options_)
    if (s.required && !s.seen) throw UsageError{"missing " + s.name + " " + s.metavar};
  return true;
}

std::string ArgParser::usage() const {
  std::ostringstream out;
  out << "usage: narrate " << command_;
  for (const auto& o : options_) {
    const std::string item = o.is_flag ? o.name : o.name + " " + o.metavar;
    out << (o.required ? " " + item : " [" + item + "]");
  }
  for (const auto& p : positionals_) out << (p.required ? " " + p.name : " [" + p.name + "]");
  if (rest_out_) out << " " << rest_.name << "...";
  out << "\n\n" << summary_ << "\n";
  if (!positionals_.empty() || !options_.empty() || rest_out_) out << "\n";
  for (const auto& p : positionals_) out << "  " << p.name << "\n      " << p.help << "\n";
  if (rest_out_) out << "  " << rest_.name << "...\n      " << rest_.help << "\n";
  for (const auto& o : options_)
    out << "  " << o.name << (o.is_flag ? "" : " " + o.metavar) << "\n      " << o.help << "\n";
  out << "  --log-level LEVEL\n      trace, debug, info, warn, error, off (default: $NARRATE_LOG "
         "or "
         "warn)\n";
  return out.str();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (*end != '\0') throw UsageError{std::string(name) + "=\"" + v + "\" is not an integer"};
  return static_cast<int>(n);
}

std::string env_string(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

int dds_domain(int flag) {
  const int domain = flag >= 0 ? flag : env_int("NARRATE_DOMAIN", 0);
  if (domain > 232) throw UsageError{"--domain must be 0 .. 232"};
  return domain;
}

void check_partition(const std::string& partition) {
  try {
    launch::check_partition(partition, "--partition");
  } catch (const InputError& e) {
    throw UsageError{e.what()};
  }
}

void stop_on_signals() { StopSignal::install().clear(); }

bool interrupted() { return StopSignal::install().requested(); }

}  // namespace narrate::cli
