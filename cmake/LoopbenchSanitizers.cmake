# -DLOOPBENCH_SANITIZE=ON builds every target with AddressSanitizer and UBSan (no recovery from UB).
# Debug information is cut to line tables (-g1, after the build type's -g): reports still name file and
# line, at a third of the size.
if(LOOPBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
