# The Task Planner's plan; topic /language/plan (reliable, transient local).
std_msgs/Header header
string instruction
string designer
string[<=512] tasks
