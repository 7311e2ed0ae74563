#include <iostream>
int main() { std::cout << "andp: command line under construction\n"; return 0; }
