import { defineConfig } from 'vite';

// The server serves dist/ at its root; relative asset paths keep the build relocatable.
// three.js goes into a chunk of its own: it changes far less often than the page, so a page
// update leaves it in the browsers' caches (hashed names, cached as immutable). uPlot and the
// QR encoder are loaded on demand (volume-plot.js, share.js), each in its own chunk too.
export default defineConfig({
  base: './',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    chunkSizeWarningLimit: 1000,
    rolldownOptions: {
      output: {
        codeSplitting: { groups: [{ name: 'three', test: /node_modules[\\/]three[\\/]/ }] },
      },
    },
  },
  server: {
    proxy: {
      '/ws': { target: 'ws://127.0.0.1:8080', ws: true },
      '/api': { target: 'http://127.0.0.1:8080' },
    },
  },
});
