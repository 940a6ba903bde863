# Writes OUT, a C++ source holding every .msg file under ROOTS as (ROS 2 type name, text): run by
# the build (idl/CMakeLists.txt), so a changed .msg file is embedded again.
#   cmake -DOUT=file.cpp -DROOTS="dir1|dir2" -P embed_msgs.cmake
# Each root holds <package>/msg/<Type>.msg.
set(body "")
string(REPLACE "|" ";" roots "${ROOTS}")
foreach(root IN LISTS roots)
  file(GLOB files RELATIVE ${root} ${root}/*/msg/*.msg)
  list(SORT files)
  foreach(rel IN LISTS files)
    string(REGEX REPLACE "\\.msg$" "" type ${rel})
    file(READ ${root}/${rel} text)
    string(APPEND body "    {\"${type}\", R\"msg(${text})msg\"},\n")
  endforeach()
endforeach()
file(WRITE ${OUT}.tmp "// Generated from the .msg files by idl/embed_msgs.cmake.\n#include \"msg_files.hpp\"\n\nnamespace narrate::msgs {\n\nconst std::vector<MsgFile>& msg_files() {\n  static const std::vector<MsgFile> files = {\n${body}  };\n  return files;\n}\n\n}  // namespace narrate::msgs\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
file(REMOVE ${OUT}.tmp)
