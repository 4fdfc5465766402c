// Writes engine/tables/edgegroup_table.inc (or the path given) from
// engine/table_generator.cpp. Usage: gen_edgegroup_table [OUTPUT]
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>

#include "engine/table_generator.h"

int main(int argc, char** argv) {
  try {
    const std::string text = eg::edgegroup_table_source();
    if (argc < 2) {
      std::cout << text;
      return 0;
    }
    std::ofstream f(argv[1], std::ios::binary);
    f << text;
    if (!f.flush()) {
      std::cerr << "gen_edgegroup_table: cannot write " << argv[1] << "\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "gen_edgegroup_table: " << e.what() << "\n";
    return 1;
  }
}
