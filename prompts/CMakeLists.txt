# The Task Planner / Optimization Designer system prompts (text files in this folder) compiled
# into the binary, so `make demo` runs on embedded defaults and an installed binary needs no data
# directory. Editing a prompt re-runs the embedding. task_planner_vision is the sentence appended
# to the Task Planner's prompt when its requests show the front camera's image (--vision).
set(NARRATE_PROMPTS
  task_planner_one_arm task_planner_two_arms
  optimization_designer_one_arm optimization_designer_two_arms
  task_planner_vision)
set(entries "")
foreach(name IN LISTS NARRATE_PROMPTS)
  set(file ${CMAKE_CURRENT_SOURCE_DIR}/${name}.md)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  file(READ ${file} text)
  string(APPEND entries "    {\"${name}\", R\"NARRATE_PROMPT(${text})NARRATE_PROMPT\"},\n")
endforeach()
configure_file(embedded_prompts.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_prompts.cpp @ONLY)
add_library(narrate_prompts STATIC ${CMAKE_CURRENT_BINARY_DIR}/embedded_prompts.cpp)
target_include_directories(narrate_prompts PUBLIC include)
target_link_libraries(narrate_prompts PRIVATE narrate_warnings)
