# A person's message to the Task Planner or the Optimization Designer; topic
# /language/feedback (reliable, transient local, keep last 64).
std_msgs/Header header
bool to_task_planner
string text
