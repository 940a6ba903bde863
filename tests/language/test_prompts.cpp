// The embedded prompts and their few-shot examples: every example shows its scene exactly as
// describe_scene writes it, every answer parses (plans) or compiles against its example scene
// (formulations), the examples cover every behaviour class, and they use only the dialect's
// names and functions (DESIGN §5). A prompt can never teach a form the product rejects.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <set>

#include "narrate/dialect/formulation.hpp"
#include "narrate/language/plan.hpp"
#include "narrate/language/scene_description.hpp"
#include "narrate/prompts/prompts.hpp"
#include "offline/rules.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

// One few-shot example of a prompt: "Example N (label).", the scene, the request, "Answer:".
struct Example {
  unsigned number = 0;
  std::string label;
  std::string scene;    ///< the description text, up to the request
  std::string request;  ///< "Instruction: ..." / "Sub-task: ..." and what follows it
  std::string answer;
};

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// Lines of one example block: the scene until a request line, the request until "Answer:", the
// answer until a blank line.
Example read_example(unsigned number, const std::string& label,
                     const std::vector<std::string>& lines) {
  Example e{number, label, "", "", ""};
  enum class Part { Scene, Request, Answer } part = Part::Scene;
  for (const auto& l : lines) {
    if (part == Part::Scene && (starts_with(l, "Instruction: ") || starts_with(l, "Sub-task: ")))
      part = Part::Request;
    if (l == "Answer:") {
      part = Part::Answer;
      continue;
    }
    std::string& to = part == Part::Scene ? e.scene : part == Part::Request ? e.request : e.answer;
    if (part == Part::Answer && l.empty()) break;
    to += l + "\n";
  }
  return e;
}

std::vector<Example> examples_of(std::string_view prompt) {
  static const std::regex header(R"(^Example ([0-9]+) \((.+)\)\.$)");
  std::vector<Example> out;
  std::vector<std::string> block;
  std::string label;
  unsigned number = 0;
  std::istringstream in{std::string(prompt)};
  const auto flush = [&] {
    if (!label.empty()) out.push_back(read_example(number, label, block));
    block.clear();
  };
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_match(line, m, header)) {
      flush();
      number = static_cast<unsigned>(std::stoul(m[1]));
      label = m[2];
    } else if (!label.empty()) {
      block.push_back(line);
    }
  }
  flush();
  return out;
}

// The scene an example's text describes, with what the description says of the grippers.
struct ExampleScene {
  SceneState scene;
  std::vector<std::string> grippers;
  MotionLimits limits;
};

ExampleScene scene_of(const std::string& text) {
  const language::offline::SceneText t = language::offline::parse_scene_text(text);
  ExampleScene s;
  for (const auto& r : t.robots) {
    ArmState a;
    a.name = r.name;
    a.position = a.x0 = r.position;
    a.psi = r.yaw;
    a.hand = r.hand;
    s.scene.arms.push_back(a);
    s.grippers.push_back(r.gripper);
  }
  for (const auto& o : t.objects) {
    ObjectState b;
    b.name = o.name;
    b.position = o.position;
    b.size = o.size;
    b.psi = o.psi;
    b.parent = o.parent;
    b.geometry = o.geometry;
    s.scene.objects.push_back(b);
  }
  s.limits = t.limits;
  validate_scene(s.scene);
  return s;
}

// The answer to a feedback example continues the conversation of the answer before it.
std::string previous_answer(const Example& e) {
  const auto at = e.request.find("Previous answer: ");
  if (at == std::string::npos) return "";
  const auto end = e.request.find('\n', at);
  return e.request.substr(at + 17, end - at - 17);
}

const char* const kPrompts[] = {"task_planner_one_arm", "task_planner_two_arms",
                                "optimization_designer_one_arm", "optimization_designer_two_arms"};

bool two_arms(const std::string& prompt) { return prompt.find("two_arms") != std::string::npos; }

TEST(Prompts, AllFourAreEmbedded) {
  EXPECT_EQ(prompts::names().size(), 5u);  // the four and the Task Planner's vision sentence
  EXPECT_THROW(prompts::get("no_such_prompt"), std::out_of_range);
  for (const char* name : kPrompts) EXPECT_GT(prompts::get(name).size(), 500u) << name;
}

TEST(Prompts, TheVisionSentenceSaysWhatTheImageIs) {
  const std::string v(prompts::get("task_planner_vision"));
  EXPECT_THAT(v, HasSubstr("front camera's current image of the scene"));
  EXPECT_EQ(std::count(v.begin(), v.end(), '\n'), 1) << "one sentence on one line";
  EXPECT_EQ(v.find('.'), v.size() - 2) << "one sentence";
}

TEST(Prompts, EveryExampleShowsItsSceneAsTheModelSeesIt) {
  for (const char* name : kPrompts) {
    const auto examples = examples_of(prompts::get(name));
    EXPECT_GE(examples.size(), 4u) << name;
    for (std::size_t i = 0; i < examples.size(); ++i) {
      const Example& e = examples[i];
      SCOPED_TRACE(std::string(name) + ": " + e.label);
      EXPECT_EQ(e.number, i + 1) << "examples are numbered in order";
      const ExampleScene s = scene_of(e.scene);
      EXPECT_EQ(s.scene.arms.size(), two_arms(name) ? 2u : 1u);
      EXPECT_FALSE(s.scene.objects.empty());
      EXPECT_GT(s.limits.max_speed, 0.0) << "the speed limit is told";
      EXPECT_EQ(e.scene, language::describe_scene({&s.scene, s.grippers, s.limits}));
    }
  }
}

TEST(Prompts, EveryTaskPlannerAnswerParses) {
  for (const char* name : {"task_planner_one_arm", "task_planner_two_arms"}) {
    const std::vector<std::string> arms =
        two_arms(name) ? std::vector<std::string>{"left", "right"} : std::vector<std::string>{""};
    for (const Example& e : examples_of(prompts::get(name))) {
      SCOPED_TRACE(std::string(name) + ": " + e.label);
      EXPECT_GE(language::parse_plan(e.answer, arms).tasks.size(), 3u);
    }
  }
}

TEST(Prompts, EveryOptimizationDesignerAnswerCompilesAgainstItsScene) {
  for (const char* name : {"optimization_designer_one_arm", "optimization_designer_two_arms"}) {
    for (const Example& e : examples_of(prompts::get(name))) {
      SCOPED_TRACE(std::string(name) + ": " + e.label);
      const auto env = dialect::Environment::from_scene(scene_of(e.scene).scene);
      for (const std::string& text : {e.answer, previous_answer(e)}) {
        if (text.empty()) continue;
        try {
          const dialect::Formulation f = dialect::compile(dialect::parse_od_answer(text), env);
          EXPECT_EQ(f.arms.size(), two_arms(name) ? 2u : 1u) << "each arm has its part";
        } catch (const std::exception& err) {
          ADD_FAILURE() << err.what() << "\n" << text;
        }
      }
    }
  }
}

// Each behaviour class, by its label and by what its answer does.
struct Behaviour {
  const char* label;
  bool (*shows)(const Example&);
};

bool has(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}
bool uses_time(const std::string& s) { return std::regex_search(s, std::regex(R"([^\w.]t\b)")); }
bool feedback(const Example& e) { return has(e.request, "\nFeedback: "); }

const std::vector<Behaviour> kDesignerBehaviours = {
    {"reach while avoiding",
     [](const Example& e) {
       return has(e.answer, "size - ca.norm_2(x") || has(e.answer, "0.15 - ca.norm_2");
     }},
    {"lift relative to x0", [](const Example& e) { return has(e.answer, "x0"); }},
    {"place on top",
     [](const Example& e) { return has(e.request, "rests on") || has(e.request, "onto"); }},
    {"time-varying motion", [](const Example& e) { return uses_time(e.answer); }},
    {"feedback: speed",
     [](const Example& e) {
       return feedback(e) && (has(e.answer, "ca.norm_2(dx") || has(e.answer, "2 * t"));
     }},
    {"feedback: distance",
     [](const Example& e) { return feedback(e) && e.answer != previous_answer(e); }},
};

const Behaviour kDistanceKeeping = {"dual-arm distance keeping", [](const Example& e) {
                                      return has(
                                          e.answer,
                                          "ca.norm_2(x0_left - x0_right) - ca.norm_2(x_left - "
                                          "x_right)");
                                    }};

const std::vector<Behaviour> kPlannerBehaviours = {
    {"reach while avoiding", [](const Example& e) { return has(e.answer, "avoiding"); }},
    {"lift", [](const Example& e) { return has(e.answer, "lift the"); }},
    {"place on top",
     [](const Example& e) { return has(e.answer, "rests on") || has(e.answer, "onto"); }},
    {"time-varying motion", [](const Example& e) { return has(e.answer, "in circles"); }},
    {"feedback", [](const Example& e) { return feedback(e); }},
};

void expect_covered(const char* prompt, std::vector<Behaviour> behaviours) {
  const auto examples = examples_of(prompts::get(prompt));
  for (const Behaviour& b : behaviours) {
    const bool shown = std::any_of(examples.begin(), examples.end(), [&](const Example& e) {
      return has(e.label, b.label) && b.shows(e);
    });
    EXPECT_TRUE(shown) << prompt << " has no example of \"" << b.label << "\"";
  }
}

TEST(Prompts, TheExamplesCoverEveryBehaviourClass) {
  expect_covered("optimization_designer_one_arm", kDesignerBehaviours);
  auto two = kDesignerBehaviours;
  two.push_back(kDistanceKeeping);
  expect_covered("optimization_designer_two_arms", two);
  expect_covered("task_planner_one_arm", kPlannerBehaviours);
  auto plans_two = kPlannerBehaviours;
  plans_two.push_back({"dual-arm distance keeping", [](const Example& e) {
                         return has(e.answer, "keeping the distance between the grippers");
                       }});
  expect_covered("task_planner_two_arms", plans_two);
}

TEST(Prompts, OnlyTheDialectsFunctionsAppear) {
  // DESIGN §5: the functions under ca. and np. (and np.linalg.norm), the constant pi.
  const std::set<std::string> contract = {
      "norm_2",  "norm_1", "norm_inf",    "sumsqr", "sum1", "dot",     "cross",
      "vertcat", "sqrt",   "exp",         "log",    "sin",  "cos",     "tan",
      "atan2",   "fabs",   "abs",         "fmax",   "fmin", "maximum", "minimum",
      "if_else", "array",  "linalg.norm", "pi",     "inf"};
  const std::regex call(R"(\b(?:ca|np)\.([a-z_0-9]+(?:\.[a-z_0-9]+)?))");
  for (const char* name : kPrompts) {
    const std::string text(prompts::get(name));
    for (auto it = std::sregex_iterator(text.begin(), text.end(), call);
         it != std::sregex_iterator(); ++it)
      EXPECT_TRUE(contract.count((*it)[1])) << name << " uses " << (*it)[0];
  }
}

TEST(Prompts, TheParserRejectsWhatTheExamplesMustNotTeach) {
  // The premise of the checks above: a wrong name or function in an example would be caught.
  const auto examples = examples_of(prompts::get("optimization_designer_one_arm"));
  ASSERT_FALSE(examples.empty());
  const auto env = dialect::Environment::from_scene(scene_of(examples[0].scene).scene);
  const auto rejected = [&](const std::string& objective) {
    try {
      dialect::compile(dialect::parse_od_answer(R"J({"objective": ")J" + objective + "\"}"), env);
    } catch (const std::exception&) {
      return true;
    }
    return false;
  };
  EXPECT_FALSE(rejected("ca.norm_2(x - red_cube.position)**2"));
  EXPECT_TRUE(rejected("ca.norm_2(x - yellow_cube.position)**2"));  // not in the scene
  EXPECT_TRUE(rejected("ca.mtimes(x, x)"));                         // not a dialect function
  EXPECT_TRUE(rejected("ca.norm_2(x_left)**2"));                    // not this robot's name
}

}  // namespace
}  // namespace narrate
