# Warning flags for every omninav target: call omninav_target_defaults(<target>).
add_library(omninav_warnings INTERFACE)
target_compile_options(omninav_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(OMNINAV_WERROR)
  target_compile_options(omninav_warnings INTERFACE -Werror)
endif()

if(OMNINAV_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
elseif(OMNINAV_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

function(omninav_target_defaults target)
  target_link_libraries(${target} PRIVATE omninav_warnings)
endfunction()
