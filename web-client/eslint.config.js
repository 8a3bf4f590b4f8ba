// ESLint for the viewer (`scripts/lint-web`): the recommended rules over the page's modules
// (src/, browser globals) and its tests (tests/, Node globals). No rule is switched off.
import js from '@eslint/js';
import globals from 'globals';

export default [
  js.configs.recommended,
  {
    files: ['src/**/*.js'],
    languageOptions: { ecmaVersion: 2024, sourceType: 'module', globals: globals.browser },
  },
  {
    files: ['tests/**/*.mjs', 'bench/**/*.mjs'],
    languageOptions: {
      ecmaVersion: 2024,
      sourceType: 'module',
      // `window` too: the callbacks given to playwright's page.evaluate run in the page.
      globals: { ...globals.node, window: 'readonly' },
    },
  },
];
