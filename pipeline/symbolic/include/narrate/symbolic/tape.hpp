#pragma once
// A graph compiled to a flat instruction list over a slot array, evaluated for many "lanes" at
// once (e.g. every stage of an MPC horizon): each instruction loops over the lanes, so dispatch
// costs once per instruction, not once per stage, and the inner loops vectorize.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "narrate/symbolic/graph.hpp"

namespace narrate::symbolic {

/// One tape instruction; operands and result are slot indices.
struct Instruction {
  Op op;
  std::uint32_t out, a, b, c;
  double value;
};

/// Immutable compiled program: inputs occupy slots [0, num_inputs), then constants, then
/// temporaries (reused once dead), so the workspace stays small.
class Tape {
 public:
  /// Compiles the nodes `outputs` of `graph`; Input nodes must have indices < num_inputs.
  Tape(const Graph& graph, std::span<const NodeId> outputs, std::uint32_t num_inputs);

  std::uint32_t num_inputs() const { return num_inputs_; }
  std::uint32_t num_outputs() const { return static_cast<std::uint32_t>(output_slots_.size()); }
  std::uint32_t num_slots() const { return num_slots_; }
  std::size_t num_instructions() const { return code_.size(); }
  std::uint32_t output_slot(std::uint32_t k) const { return output_slots_[k]; }
  const std::vector<std::pair<std::uint32_t, double>>& constants() const { return constants_; }
  const std::vector<Instruction>& code() const { return code_; }

  /// Runs the program on a workspace of num_slots() * lanes doubles (slot-major); lanes must
  /// be a multiple of 4 (Evaluator pads).
  void run(double* workspace, std::size_t lanes) const;

 private:
  std::vector<Instruction> code_;
  std::vector<std::pair<std::uint32_t, double>> constants_;
  std::vector<std::uint32_t> output_slots_;
  std::uint32_t num_inputs_ = 0;
  std::uint32_t num_slots_ = 0;
};

/// A tape with its own workspace for a fixed number of lanes.
class Evaluator {
 public:
  Evaluator() = default;
  Evaluator(std::shared_ptr<const Tape> tape, std::size_t lanes);

  std::size_t lanes() const { return lanes_; }
  /// Doubles between one slot's lanes and the next slot's (lanes rounded up to 4).
  std::size_t stride() const { return stride_; }
  const Tape& tape() const { return *tape_; }
  bool valid() const { return tape_ != nullptr; }
  /// Lane array of input i (write before run()).
  double* input(std::uint32_t i) { return &work_[static_cast<std::size_t>(i) * stride_]; }
  /// Lane array of output k (read after run()).
  const double* output(std::uint32_t k) const {
    return &work_[static_cast<std::size_t>(tape_->output_slot(k)) * stride_];
  }
  void run() { tape_->run(work_.data(), stride_); }

 private:
  std::shared_ptr<const Tape> tape_;
  std::size_t lanes_ = 0;
  std::size_t stride_ = 0;
  std::vector<double> work_;
};

}  // namespace narrate::symbolic
